/* teach.h -- MCOM-30's teach mode, shared by its three files:
 * mcom30_teach.c (TEACH itself: the keys, RECORD, DELETE), mcom30_jog.c
 * (the jog) and mcom30_pendant.c (the pendant's display). */
#ifndef TEACH_H
#define TEACH_H

#define NSPEEDS 3                /* jog speeds: LOW, MED, HIGH */

/* mcom30_teach.c: the operator's choices and the jog key */
extern int t_world, t_axis, t_speed;
extern int t_key;                /* +1 / -1 while a jog key is held, else 0 */
extern int t_latch;              /* the direction a limit stopped: not again until the key is let go */

/* mcom30_jog.c */
extern int t_dir;                /* the jog's direction; 0 while the arm stands */
extern long t_j[];               /* the joints of the last point sent (joint units) */
extern long t_pose[];            /* world mode: the tool's pose there */
extern char *t_why;              /* what stopped the jog, told once the arm stands */
void jog_here(void);              /* t_j and t_pose: where the arm stands */
void jog_begin(int dir);
void jog_stretch(void);          /* one tick of the jog under way */

/* mcom30_pendant.c */
void display_reset(void);
void display_pump(void);         /* send what the line takes now; refresh the rows */
void display_flush(void);        /* everything out (leaving TEACH) */
void say(char *text);            /* row 2: a message instead of the pose ("": the pose) */

#endif
