/* MCOM-30 (the paper's Table 1: demo program, path planning, teach mode
 * and interrupt programs), part 1: the servo system's start-up (default
 * gains, the following-error limit), ZERO-RETURN (homing every axis on its
 * home switch), the joints <-> encoder counts, and HERE.  The planner is
 * mcom30_plan.c, the motion commands mcom30_move.c; mcom30.h joins them. */
#include "board.h"
#include "arm.h"
#include "io.h"
#include "conio.h"
#include "lang.h"
#include "servo.h"
#include "exec.h"
#include "mcom30.h"
#include "diag.h"

#define HOME_TIMEOUT 6000      /* ticks: 60 s per axis */


/* Default gains for the arm (Kp, Kd, Ki shift, bias): docs/dpram.md;
 * the numbers come from sim/params.py through board.h. */
static unsigned char default_gains[NAXES][4] = DEFAULT_GAINS;
/* Homing speeds, counts per 2 ms servo tick: 5 deg/s, 5 deg/s, 20 mm/s, 5 deg/s. */
static int home_step[NAXES] = {11, 9, 8, 6};

int axis_block(axis)
int axis;
{
    return DP_AXIS + AX_SIZE * axis;
}

static long read_actual(b)
int b;
{
    int k;
    long v = 0;
    for (k = 3; k >= 0; k--)
        v = (v << 8) | dp_peek(b + k);
    return v;
}

/* An axis' 32-bit position: read until two readings agree, since the 8085
 * may be writing it between the bytes. */
long servo_actual(axis)
int axis;
{
    int b = axis_block(axis) + AX_ACTUAL;
    long v = read_actual(b), w;
    while ((w = read_actual(b)) != v)
        v = w;
    return v;
}

/* A 16-bit count of the axis (a setpoint, a caught edge) as a 32-bit
 * position: the one nearest the axis' position now. */
long axis_extend(axis, count)
int axis;
unsigned count;
{
    long act = servo_actual(axis);
    return act + (int)(count - (unsigned)act);
}

static int home_made(axis)
int axis;
{
    return dp_peek(axis_block(axis) + AX_SWITCH) & 1;
}

void wait_tick()
{
    unsigned t = ticks[0];
    while (ticks[0] == t)
        irq_wait();
}

/* At power-on: the gains and the following-error limit. */
void servo_init()
{
    int a, k;
    for (a = 0; a < NAXES; a++)
        for (k = 0; k < 4; k++)
            dp_poke(axis_block(a) + AX_KP + k, default_gains[a][k]);
    dp_poke(DP_FLIMIT, FLIMIT_DEFAULT & 0xFF);
    dp_poke(DP_FLIMIT + 1, FLIMIT_DEFAULT >> 8);
}

/* Drive one axis by `step` counts a servo tick, through the setpoint ring,
 * until its home switch reads `want`; then stop it (what is still queued
 * is dropped).  0, or -1 on a timeout or a servo fault. */
static int seek(axis, step, want)
int axis;
int step;
int want;
{
    long steps[NAXES];
    static int no_ff[NAXES];
    int n = 0;
    steps[0] = steps[1] = steps[2] = steps[3] = 0;
    steps[axis] = 256L * step;
    while (home_made(axis) != want) {
        if (dp_peek(DP_FAULT) || diag_fault || ++n > HOME_TIMEOUT) {
            seg_flush();
            return -1;
        }
        seg_push(steps, no_ff, 5);
    }
    seg_flush();
    seg_wait();
    return 0;
}

/* Find the home switch's edge: fast onto it, back off, then onto it again
 * at an eighth of the speed, so the position caught is within a few counts
 * of the edge. */
static int home_axis(axis)
int axis;
{
    int step = home_step[axis];
    int dir = axis == 2 ? -1 : 1;                /* Z: home is at the top, up is negative */
    int slow = step / 8 ? step / 8 : 1, edges;
    seg_wait();
    dp_poke(DP_SERVO, dp_peek(DP_SERVO) | (1 << axis));   /* held where it stands */
    wait_tick();
    if (home_made(axis) && seek(axis, -dir * step, 0))
        return -1;                               /* first off the switch ... */
    if (seek(axis, dir * step, 1))               /* ... onto it ... */
        return -1;
    if (seek(axis, -dir * step, 0))              /* ... off again ... */
        return -1;
    edges = dp_peek(axis_block(axis) + AX_EDGES);
    if (seek(axis, dir * slow, 1))               /* ... and slowly on: */
        return -1;
    if (dp_peek(axis_block(axis) + AX_EDGES) == edges)
        return -1;                               /* (cannot be: the switch changed) */
    home_count[axis] = axis_extend(axis, dp_peekw(axis_block(axis) + AX_EDGE));   /* the count the 8085 caught at the edge */
    return 0;
}

void mcom_zero_return(args)
char *args;
{
    static int order[NAXES] = {2, 0, 1, 3};      /* the quill up first */
    int k, a;
    if (!at_end(args)) {
        con_puts("? ZERO-RETURN takes no arguments\n");
        return;
    }
    if (!servo_ok) {
        con_puts("? ZERO-RETURN: no servo board (it did not answer at power-on)\n");
        return;
    }
    if (diag_clear())                            /* what the main board found, if it has gone */
        return;
    if (!(inb(PPI_C) & PPI_C_ESTOP)) {
        con_puts("? ZERO-RETURN: the E-stop chain is open (release the button first)\n");
        return;
    }
    homed = 0;
    dp_poke(DP_FAULT, 0);                        /* a fault is cleared by homing again */
    for (k = 0; k < NAXES; k++) {
        a = order[k];
        con_puts("ZERO-RETURN ");
        con_puts(axis_names[a]);
        con_puts("\n");
        if (home_axis(a)) {
            dp_poke(DP_SERVO, 0);
            con_puts("? ZERO-RETURN: ");
            con_puts(axis_names[a]);
            if (servo_fault()) {
                con_puts(": ");
                con_puts(exec_error);
                con_puts("\n");
            } else
                con_puts(": no home switch within 60 s; amplifiers off\n");
            return;
        }
    }
    homed = 1;
    con_puts("ZERO-RETURN: all axes homed\n");
}

/* ---- joints and counts ------------------------------------------------
 * Joint units: J1, J2, J4 in 0.0001 deg, Z in 0.01 mm (kin_joint's).
 * Encoder counts per unit: ARM_CPU_NUM / ARM_CPU_DEN (arm.h, exact, from
 * sim/params.py's drives).  Each axis' zero is its home edge, except Z's:
 * the quill's home switch is made within 1 mm of the top (board.md), so
 * that edge is Z = ARM_Z_HOME. */
static long cpu_num[NAXES] = ARM_CPU_NUM;
static long cpu_den[NAXES] = ARM_CPU_DEN;

long to_counts(axis, j)
int axis;
long j;
{
    long d = cpu_den[axis];
    if (axis == AXIS_Z)
        j -= ARM_Z_HOME;
    j *= cpu_num[axis];
    return home_count[axis] + (j + (j < 0 ? -(d / 2) : d / 2)) / d;    /* to the nearest count */
}

long to_joint(axis, c)
int axis;
long c;
{
    c = (c - home_count[axis]) * cpu_den[axis] / cpu_num[axis];
    return axis == AXIS_Z ? c + ARM_Z_HOME : c;
}

/* The arm's joints from the encoders, in joint units. */
void arm_joints(j)
long *j;
{
    int a;
    for (a = 0; a < NAXES; a++)
        j[a] = to_joint(a, servo_actual(a));
}

/* ... and its pose (kin_pose), through the forward kinematics: HERE,
 * GETP and the editor's T. */
void arm_pose()
{
    arm_joints(kin_joint);
    mlib_fk();
}

/* HERE loc: the arm's present pose into a location. */
void mcom_here(args)
char *args;
{
    char name[NAME_MAX + 1];
    char *p = skip_spaces(args);
    int n = 0;
    if (!homed) {
        con_puts("? HERE: the arm is not homed (ZERO-RETURN first)\n");
        return;
    }
    while (is_letter(*p) && n < NAME_MAX)
        name[n++] = *p++;
    name[n] = 0;
    if (!n || !at_end(p)) {
        con_puts("? HERE loc: one location name (letters, at most 5)\n");
        return;
    }
    arm_pose();
    if (loc_store(name, kin_pose, "HERE"))
        return;
    con_puts(name);
    con_puts(" set from the arm\n");
}
