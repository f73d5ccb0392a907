/* MCOM-30 -- demo program, path planning, teach mode and interrupt
 * programs (the paper's Table 1).  So far: the servo system's start-up
 * (default gains), ZERO-RETURN (homing every axis on its home switch) and
 * HERE (the arm's pose into a location). */
#include "board.h"
#include "io.h"
#include "conio.h"
#include "lang.h"

#define NAXES 4
#define HOME_TIMEOUT 6000      /* ticks: 60 s per axis */

int homed;                     /* ZERO-RETURN done: joint zeros known */
long home_count[NAXES];        /* each axis' encoder position at its home edge */

/* Default gains for the arm (Kp, Kd, Ki shift, bias): docs/dpram.md;
 * the numbers come from sim/params.py through board.h. */
static unsigned char default_gains[NAXES][4] = DEFAULT_GAINS;
/* Homing speeds, counts per 10 ms tick: 5 deg/s, 5 deg/s, 20 mm/s, 5 deg/s. */
static int home_step[NAXES] = {55, 44, 40, 28};
static char *axis_names[NAXES] = {"J1", "J2", "Z", "J4"};

static int block(axis)
int axis;
{
    return DP_AXIS + AX_SIZE * axis;
}

static void set_setpoint(axis, count)
int axis;
unsigned count;
{
    dp_poke(block(axis) + AX_SETPT, count & 0xFF);
    dp_poke(block(axis) + AX_SETPT + 1, count >> 8);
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
    int b = block(axis) + AX_ACTUAL;
    long v = read_actual(b), w;
    while ((w = read_actual(b)) != v)
        v = w;
    return v;
}

static int home_made(axis)
int axis;
{
    return dp_peek(block(axis) + AX_SWITCH) & 1;
}

static void wait_tick()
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
            dp_poke(block(a) + AX_KP + k, default_gains[a][k]);
    dp_poke(DP_FLIMIT, 4000 & 0xFF);
    dp_poke(DP_FLIMIT + 1, 4000 >> 8);
}

/* Drive one axis' setpoint by `step` counts a tick until its home switch
 * reads `want`; 0, or -1 on a timeout or a servo fault. */
static int seek(axis, sp, step, want)
int axis;
unsigned *sp;
int step;
int want;
{
    int n = 0;
    while (home_made(axis) != want) {
        if (dp_peek(DP_FAULT) || ++n > HOME_TIMEOUT)
            return -1;
        *sp += step;
        set_setpoint(axis, *sp);
        wait_tick();
    }
    return 0;
}

/* Find the home switch's edge: fast onto it, back off, then onto it again
 * at an eighth of the speed, so the position caught is within a few counts
 * of the edge. */
static int home_axis(axis)
int axis;
{
    unsigned sp = (unsigned)servo_actual(axis);
    int step = home_step[axis];
    int dir = axis == 2 ? -1 : 1;                /* Z: home is at the top, up is negative */
    set_setpoint(axis, sp);
    dp_poke(DP_SERVO, dp_peek(DP_SERVO) | (1 << axis));
    if (home_made(axis) && seek(axis, &sp, -dir * step, 0))
        return -1;                               /* first off the switch ... */
    if (seek(axis, &sp, dir * step, 1))          /* ... onto it ... */
        return -1;
    if (seek(axis, &sp, -dir * step, 0))         /* ... off again ... */
        return -1;
    return seek(axis, &sp, dir * (step / 8), 1);  /* ... and slowly on */
}

void mcom_zero_return(args)
char *args;
{
    static int order[NAXES] = {2, 0, 1, 3};      /* the quill up first */
    int k, a;
    extern int servo_ok;
    if (!at_end(args)) {
        con_puts("? ZERO-RETURN takes no arguments\n");
        return;
    }
    if (!servo_ok) {
        con_puts("? ZERO-RETURN: no servo board (it did not answer at power-on)\n");
        return;
    }
    homed = 0;
    dp_poke(DP_FAULT, 0);
    for (k = 0; k < NAXES; k++) {
        a = order[k];
        con_puts("ZERO-RETURN ");
        con_puts(axis_names[a]);
        con_puts("\n");
        if (home_axis(a)) {
            dp_poke(DP_SERVO, 0);
            con_puts("? ZERO-RETURN: ");
            con_puts(axis_names[a]);
            con_puts(dp_peek(DP_FAULT) ? ": servo fault (following error); amplifiers off\n"
                                       : ": no home switch within 60 s; amplifiers off\n");
            return;
        }
        home_count[a] = servo_actual(a);
    }
    homed = 1;
    con_puts("ZERO-RETURN: all axes homed\n");
}

/* The arm's joints from the encoders: 0.0001 deg (J1, J2, J4), 0.01 mm (Z). */
void arm_joints(j)
long *j;
{
    j[0] = (servo_actual(0) - home_count[0]) * 9;              /* 1111.1 counts per degree */
    j[1] = (servo_actual(1) - home_count[1]) * 45 / 4;         /* 888.9 */
    j[2] = (servo_actual(2) - home_count[2]) / 2;              /* 200 counts per mm */
    j[3] = (servo_actual(3) - home_count[3]) * 18;             /* 555.6 */
}

/* HERE loc: the arm's present pose into a location. */
void mcom_here(args)
char *args;
{
    char name[NAME_MAX + 1];
    char *p = skip_spaces(args);
    int n = 0;
    extern long kin_pose[], kin_joint[];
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
    arm_joints(kin_joint);
    mlib_fk();
    if (loc_store(name, kin_pose, "HERE"))
        return;
    con_puts(name);
    con_puts(" set from the arm\n");
}
