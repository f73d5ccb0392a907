/* mlib.h -- MLIB-C (the paper's Table 1): the language's arithmetic and
 * number formats, the arm's fixed-point kinematics and the path planner's
 * profile (mlib.c), and its inner loops in 8086 assembly (mlibmath.s). */
#ifndef MLIB_H
#define MLIB_H

/* numbers and formats */
int parse_fixed(char **p, long *out, int decimals);
void put_fixed(long v, int decimals);
void put_long(long v);
int fixed_text(char *buf, long v, int decimals);
unsigned get16(char *p);
void put16(char *p, unsigned v);
long get32(char *p);
void put32(char *p, long v);
void mem_move(char *dst, char *src, int n);
void mem_set(char *dst, int c, int n);
int str_len(char *s);
int str_eq(char *a, char *b);     /* the one string compare */
int str_cat(char *buf, int n, char *s, int max);

/* kinematics: joints J1, J2, J4 in 0.0001 deg, Z in 0.01 mm; poses x, y,
 * z in 0.01 mm, roll in 0.01 deg */
extern long kin_pose[4];
extern long kin_joint[4];
int mlib_ik(int righty);          /* kin_pose -> kin_joint; -1 out of reach */
void mlib_fk(void);               /* kin_joint -> kin_pose */
long mlib_atan2(long y, long x);
long mlib_sin(long a);
long mlib_cos(long a);

/* path planning: a synchronized trapezoidal profile over n axes */
int mlib_plan(long *d, long *vmax, long *amax, int n);
unsigned mlib_profile(int k);     /* the fraction (0..65536) of the way at tick k */
extern int plan_T, plan_Ta;

/* mlibmath.s */
unsigned long isqrt32(unsigned long n);                    /* rounded to the nearest */
unsigned long frac20(unsigned long num, unsigned long den); /* num/den x 2^20, num <= den < 2^30 */
long mulfrac(long d, unsigned f);                           /* d x f / 65536 */

#endif
