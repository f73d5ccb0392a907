/* mcom30.h -- MCOM-30 (the paper's Table 1): the servo system, homing,
 * HERE and the motion planner, in mcom30_home.c, mcom30_plan.c and
 * mcom30_move.c.  The first part is what the other modules call; the
 * second what MCOM-30's own files share. */
#ifndef MCOM30_H
#define MCOM30_H

/* mcom30_teach.c: TEACH, jogging from the pendant */
void mcom_teach(char *args);

/* mcom30_home.c: start-up, ZERO-RETURN, joints and counts, HERE */
void servo_init(void);
void mcom_zero_return(char *args);
void mcom_here(char *args);
void arm_joints(long *j);         /* the joints from the encoders, joint units */
void arm_pose(void);              /* ... and the pose, into kin_pose */
long servo_actual(int axis);      /* an axis' position, the 8085's 32-bit count */
extern int homed;

/* mcom30_move.c: the motion commands (RUN-COM's executors call these) */
int motion_move(long *pose, char *name);
int motion_line(long *pose, char *name, int input);
int motion_via(long *pose, char *name);
int motion_path(long *pose, char *name);
int motion_z(long dz, char *name);
int motion_ready(void);
extern int via_n;                 /* VPNT points waiting for MOVEP */

/* mcom30_plan.c */
void plan_sync(void);             /* the planner starts from where the setpoints stand */
void plan_emit(long *c, int last);   /* one segment towards c (counts); last: landing on it */
int motion_settle(void);          /* in position: 0, or -1 on a servo fault */
int servo_fault(void);            /* a fault standing: told into exec_error, the arm unhomed */
int servo_fault_new(void);        /* a servo fault not told yet (in exec_error) */
extern unsigned seg_starved;      /* moves during which the setpoint ring ran dry */

/* ---- shared by MCOM-30's files ---- */
#define F_ONE 65536L              /* a whole path: f runs 0..F_ONE */
extern char *axis_names[];
extern long home_count[];
extern long sent[];               /* where the queued setpoints arrive, counts */
extern int motion_input;          /* XMOVE: the input that stops the move (1..8), or 0 */
int axis_block(int axis);         /* the axis' dual-port RAM block */
long axis_extend(int axis, unsigned count);  /* a 16-bit count made 32-bit, nearest the position now */
void wait_tick(void);
long to_counts(int axis, long j);
long to_joint(int axis, long c);
int speed_pct(void);
int motion_start(char *cmd, char *what);
int m_fail(char *text, char *name);
char *limits_check(long *j);
extern int limit_axis, limit_upper;   /* the last limit limits_check found broken */
long wrap_j4(long j, long near);
char *pose_joints(long *pose, int righty, long *j, int either);
void sent_joints(long *j);
int follow(int (*point)(long f, long *c), int every);

#endif
