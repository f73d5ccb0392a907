/* MCOM-30 -- demo program, path planning, teach mode and interrupt
 * programs (the paper's Table 1).  So far: the servo system's start-up
 * (default gains), ZERO-RETURN (homing every axis on its home switch),
 * HERE (the arm's pose into a location), and the planner behind every
 * motion command (MOVE, MOVES, MOVEP, XMOVE, UP, DOWN, READY). */
#include "board.h"
#include "arm.h"
#include "io.h"
#include "conio.h"
#include "lang.h"
#include "servo.h"
#include "exec.h"

#define HOME_TIMEOUT 6000      /* ticks: 60 s per axis */

int homed;                     /* ZERO-RETURN done: joint zeros known */
long home_count[NAXES];        /* each axis' encoder position at its home edge */

/* Default gains for the arm (Kp, Kd, Ki shift, bias): docs/dpram.md;
 * the numbers come from sim/params.py through board.h. */
static unsigned char default_gains[NAXES][4] = DEFAULT_GAINS;
/* Homing speeds, counts per 2 ms servo tick: 5 deg/s, 5 deg/s, 20 mm/s, 5 deg/s. */
static int home_step[NAXES] = {11, 9, 8, 6};
static char *axis_names[NAXES] = AXIS_NAMES;

static int block(axis)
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
    int b = block(axis) + AX_ACTUAL;
    long v = read_actual(b), w;
    while ((w = read_actual(b)) != v)
        v = w;
    return v;
}

/* A 16-bit count of the axis (a setpoint, a caught edge) as a 32-bit
 * position: the one nearest the axis' position now. */
static long extend(axis, count)
int axis;
unsigned count;
{
    long act = servo_actual(axis);
    return act + (int)(count - (unsigned)act);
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
        if (dp_peek(DP_FAULT) || ++n > HOME_TIMEOUT) {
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
    edges = dp_peek(block(axis) + AX_EDGES);
    if (seek(axis, dir * slow, 1))               /* ... and slowly on: */
        return -1;
    if (dp_peek(block(axis) + AX_EDGES) == edges)
        return -1;                               /* (cannot be: the switch changed) */
    home_count[axis] = extend(axis, dp_peekw(block(axis) + AX_EDGE));   /* the count the 8085 caught at the edge */
    return 0;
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
            con_puts(dp_peek(DP_FAULT) ? ": servo fault (following error); amplifiers off\n"
                                       : ": no home switch within 60 s; amplifiers off\n");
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

static long to_counts(axis, j)
int axis;
long j;
{
    long d = cpu_den[axis];
    if (axis == AXIS_Z)
        j -= ARM_Z_HOME;
    j *= cpu_num[axis];
    return home_count[axis] + (j + (j < 0 ? -(d / 2) : d / 2)) / d;    /* to the nearest count */
}

static long to_joint(axis, c)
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
    extern long kin_joint[];
    arm_joints(kin_joint);
    mlib_fk();
}

/* ---- motion --------------------------------------------------------------
 * A move is a path from where the setpoints stand to a target, a point on
 * it for every fraction f (0..65536) of the way; the planner (MLIB-C's
 * trapezoidal profile) gives f for every 10 ms tick, and each tick's
 * point becomes one segment of the setpoint ring: a step per axis for the
 * five servo ticks of it (the 8085 interpolates).  The steps are in 1/256
 * counts, so `sent256` keeps where the queued setpoints will be, and each
 * tick's step makes up what the last left over; the move's last segment,
 * one servo tick long, lands on the whole count. */
#define F_ONE 65536L

int mlib_ik();
int mlib_plan();
unsigned mlib_profile();
extern int plan_T, plan_Ta;
long mulfrac();
unsigned long isqrt32();
unsigned long frac20();
void runcom_grip();
#define INPOS_TICKS 100               /* 1 s to settle in position, at most */

/* Top speeds, counts per 10 ms tick, and accelerations, per tick^2, at
 * 100 % (J1 90 deg/s, J2 120 deg/s, Z 250 mm/s, J4 180 deg/s; top speed
 * in 0.25 s); the straight line's: 300 mm/s, 1200 mm/s^2, in 0.01 mm. */
static long vmax100[NAXES] = {1000, 1067, 500, 1000};
static long amax100[NAXES] = {40, 43, 20, 40};
static int inpos[NAXES] = {40, 40, 20, 40};   /* counts: "arrived" */
#define LINE_V 300L
#define LINE_A 12L
/* READY: the quill up, the elbow bent 90 degrees, the wrist square. */
static long ready_joint[NAXES] = {0L, 900000L, 0L, 0L};

long sent[NAXES];                     /* where the queued setpoints arrive, counts */
unsigned seg_starved;                 /* moves during which the setpoint ring ran dry */
static long sent256[NAXES];           /* the same in 1/256 counts */
static long last_step[NAXES];         /* the last segment's steps, 1/256 count per servo tick */
static unsigned ff_gain[NAXES][3] = FF_GAINS; /* KV, KA, KC: sim/arm.py, through board.h */

/* A long's two words (the 8086 is little-endian): signs and zero tests
 * without bcc's long-compare helpers, in the planner's every tick. */
#define HI(x) (((int *)&(x))[1])
#define LO(x) (((int *)&(x))[0])
static long m_from[NAXES], m_to[NAXES];       /* a joint move's ends, counts */
static long l_from[4], l_to[4];               /* a line's ends (pose units) */
static int l_righty;
static long l_j4;                             /* the wrist on the line, last tick */
static int m_fail();
static int stalled();
static char *m_cmd;                           /* the command, for messages */
static char *m_what;                          /* and its location's name */
static int motion_input;                      /* XMOVE: the input that stops the move (1..8), or 0 */

#define VIA_MAX 8
static long via_pose[VIA_MAX][4];
static char *via_name[VIA_MAX];
int via_n;                                    /* VPNT points waiting for MOVEP */
static long p_len[VIA_MAX + 1];               /* MOVEP: each leg's length (ticks x 1000 at top speed) */
static long p_joint[VIA_MAX + 2][NAXES];      /* its corners, counts */
static int p_legs;
static long p_total;

extern int prog_speed;
extern long kin_pose[], kin_joint[];

/* The monitor's SPEED x the program's, %. */
static int speed_pct()
{
    int s = (int)((long)(unsigned char)store[ST_SPEED] * prog_speed / 100);
    return s < 1 ? 1 : s;
}

/* Where the setpoints stand now (the ring idle), counts. */
static void sync_sent()
{
    int a;
    for (a = 0; a < NAXES; a++) {
        sent[a] = extend(a, dp_peekw(block(a) + AX_SETPT));
        sent256[a] = sent[a] * 256;
        last_step[a] = 0;
    }
}

/* The feed-forward for a segment's step v and its change dv: viscous drag,
 * inertia and Coulomb friction in DAC steps (sim/arm.py's model). */
static int feed_forward(a, v, dv)
int a;
long v;
long dv;
{
    /* (each product is a few hundred steps at the arm's top speeds and
     * accelerations: an int holds the sum) */
    int f = (int)mulfrac(v, ff_gain[a][0]) + (int)mulfrac(dv, ff_gain[a][1]);
    if (HI(v) < 0)
        f -= ff_gain[a][2];
    else if (HI(v) | LO(v))
        f += ff_gain[a][2];
    return f > 1500 ? 1500 : f < -1500 ? -1500 : f;
}

/* sent[] from sent256[], to the nearest count. */
static void sent_round()
{
    int a;
    for (a = 0; a < NAXES; a++)
        sent[a] = (sent256[a] + 128) >> 8;
}

/* One 10 ms segment towards `c` (counts), or (last) the one servo tick
 * that lands on it exactly. */
static void emit(c, last)
long *c;
int last;
{
    long steps[NAXES], d;
    int ff[NAXES], a, any = 0;
    for (a = 0; a < NAXES; a++) {
        d = c[a] * 256 - sent256[a];
        steps[a] = last ? d : mulfrac(d, 13107);       /* d / 5 (what it leaves, the next takes up) */
        sent256[a] += last ? d : 5 * steps[a];
        ff[a] = last ? 0 : feed_forward(a, steps[a], steps[a] - last_step[a]);
        last_step[a] = last ? 0 : steps[a];
        any |= HI(d) | LO(d);
    }
    if (last)
        sent_round();                 /* (in a move only its end matters) */
    if (!last || any)
        seg_push(steps, ff, last ? 1 : 5);
}

/* The joints (joint units) within the soft limits?  0, or the message. */
static char limit_msg[48];
static char *limits_check(j)
long *j;
{
    int a;
    long v, lo, hi;
    for (a = 0; a < NAXES; a++) {
        v = a == 2 ? j[a] : j[a] / 100;                        /* the store's 0.01 units */
        lo = get32(ST(ST_LIMITS + 8 * a));
        hi = get32(ST(ST_LIMITS + 8 * a + 4));
        if (v < lo || v > hi) {
            str_cat(limit_msg, str_cat(limit_msg, str_cat(limit_msg, 0, axis_names[a], 47),
                                       v < lo ? " would be below its lower" : " would be above its upper", 47),
                    " soft limit", 47);
            return limit_msg;
        }
    }
    return 0;
}

/* J4 within -180..180 degrees, or near `near` (a line keeps it continuous). */
static long wrap_j4(j, near)
long j;
long near;
{
    while (j - near > 1800000L)
        j -= 3600000L;
    while (j - near < -1800000L)
        j += 3600000L;
    return j;
}

/* A pose (location units) to joints: the elbow as given, or else the
 * other; 0, or an error message. */
static char *pose_joints(pose, righty, j, either)
long *pose;
int righty;
long *j;
int either;
{
    int k, try;
    char *why = 0;
    for (try = 0; try < (either ? 2 : 1); try++) {
        for (k = 0; k < 4; k++)
            kin_pose[k] = pose[k];
        if (mlib_ik(try ? !righty : righty))
            return "out of the arm's reach";
        kin_joint[3] = wrap_j4(kin_joint[3], 0L);
        why = limits_check(kin_joint);
        if (!why) {
            for (k = 0; k < NAXES; k++)
                j[k] = kin_joint[k];
            return 0;
        }
    }
    return why;
}

/* The commanded joints (where the setpoints will stand), joint units. */
static void sent_joints(j)
long *j;
{
    int a;
    for (a = 0; a < NAXES; a++)
        j[a] = to_joint(a, sent[a]);
}

static int point_joint(f, c)
long f;
long *c;
{
    int a, end = f >= F_ONE;
    for (a = 0; a < NAXES; a++)
        c[a] = end ? m_to[a] : m_from[a] + mulfrac(m_to[a] - m_from[a], (unsigned)f);
    return 0;
}

static int point_line(f, c)
long f;
long *c;
{
    int k;
    for (k = 0; k < 4; k++)
        kin_pose[k] = f >= F_ONE ? l_to[k] : l_from[k] + mulfrac(l_to[k] - l_from[k], (unsigned)f);
    if (mlib_ik(l_righty))
        return -1;
    l_j4 = kin_joint[3] = wrap_j4(kin_joint[3], l_j4);
    for (k = 0; k < NAXES; k++)
        c[k] = to_counts(k, kin_joint[k]);
    return 0;
}

static int point_path(f, c)
long f;
long *c;
{
    long s = f >= F_ONE ? p_total : mulfrac(p_total, (unsigned)f), g;
    int leg = 0, a;
    while (leg < p_legs - 1 && s > p_len[leg]) {
        s -= p_len[leg];
        leg++;
    }
    if (s >= p_len[leg]) {
        for (a = 0; a < NAXES; a++)
            c[a] = p_joint[leg + 1][a];
        return 0;
    }
    g = (long)(frac20((unsigned long)s, (unsigned long)p_len[leg]) >> 4);   /* 0..65535 along the leg */
    for (a = 0; a < NAXES; a++)
        c[a] = p_joint[leg][a] + mulfrac(p_joint[leg + 1][a] - p_joint[leg][a], (unsigned)g);
    return 0;
}

/* A fault on the servo board (DP_FAULT: 10h x kind + axis + 1): which
 * axis and why, and the arm is off now.  Every fault is told once, where
 * it is seen first: in a move, between a program's lines, or at the
 * console while it waits (main.c). */
static int fault_told;                /* the fault last reported */

static int servo_fault()
{
    int f = dp_peek(DP_FAULT);
    if (!f)
        return 0;
    seg_flush();
    homed = 0;
    fault_told = f;
    str_cat(exec_errbuf, str_cat(exec_errbuf, str_cat(exec_errbuf, 0, "servo fault on ", 79),
                                 axis_names[(f & 15) - 1 & 3], 79),
            (f >> 4) == 2 ? ": limit switch; amplifiers off" : ": following error; amplifiers off", 79);
    exec_error = exec_errbuf;
    return 1;
}

/* A fault not told yet?  Then it is composed in exec_error. */
int servo_fault_new()
{
    int f = dp_peek(DP_FAULT);
    if (!f) {
        fault_told = 0;
        return 0;
    }
    return f != fault_told && servo_fault();
}

/* The path's fraction at tick k: the planned profile, or once stopping
 * has begun (at tick f_ks, fraction f_fs, f_dfs a tick) the deceleration. */
static int f_ks, f_end;
static long f_fs, f_dfs, f_acc;
static int f_stopping;

static long f_at(k)
int k;
{
    long j;
    if (f_stopping) {
        j = k - f_ks;
        return f_fs + j * f_dfs - f_acc * (j * (j + 1) / 2);
    }
    return k >= plan_T ? F_ONE : (long)mlib_profile(k);
}

/* Follow a planned path (plan_T, plan_Ta) through `point`, one segment a
 * 10 ms tick.  `every`: how many ticks apart `point` is asked (the
 * straight line's inverse kinematics takes half a tick, so it is solved
 * every fourth tick and the joints interpolated in between: chords of a
 * few mm, far inside the path's tolerance).  On Ctrl-C / ESC or XMOVE's
 * input the arm slows down at the profile's deceleration and stops on the
 * path.  X_NEXT, X_ABORT or X_ERROR. */
static int follow(point, every)
int (*point)();
int every;
{
    long c[NAXES], c0[NAXES], c1[NAXES];
    unsigned g;
    int k, a, r = X_NEXT, settle, k0 = 0, k1 = 0, dry = dp_peek(DP_RDRY), abort, input;
    f_acc = F_ONE / ((long)plan_Ta * (plan_T - plan_Ta)) + 1;
    f_stopping = 0;
    f_end = plan_T;
    for (a = 0; a < NAXES; a++)
        c0[a] = c1[a] = c[a] = sent[a];
    for (k = 1; k <= f_end; k++) {
        if (servo_fault())
            return X_ERROR;
        if (seg_stalled)
            return stalled();
        abort = !f_stopping && x_abort_key();
        input = !f_stopping && motion_input && (inb(PPI_A) >> (motion_input - 1) & 1);
        if (abort || input) {
            if (!input)
                r = X_ABORT;                  /* (XMOVE's input: the run goes on) */
            f_fs = k > 1 ? f_at(k - 1) : 0;   /* from the last tick's fraction and speed */
            f_dfs = f_fs - (k > 2 ? f_at(k - 2) : 0);
            f_stopping = 1;
            f_ks = k - 1;
            f_end = f_ks + (int)(f_dfs / f_acc);
            k0 = k - 1;                       /* and from the point it reached */
            for (a = 0; a < NAXES; a++)
                c0[a] = c[a];
            k1 = k0;
            if (f_end < k)
                break;
        }
        if (k > k1) {                         /* the next point to aim at */
            k0 = k1;
            for (a = 0; a < NAXES; a++)
                c0[a] = c1[a];
            k1 = k0 + every > f_end ? f_end : k0 + every;
            if ((*point)(f_at(k1), c1)) {
                seg_flush();
                return m_fail("the path leaves the arm's reach", m_what);
            }
        }
        if (k == k1)
            g = 0;
        else if (k1 - k0 == 4)
            g = (unsigned)(k - k0) << 14;     /* (the usual span: no division) */
        else
            g = (unsigned)(((unsigned long)(k - k0) << 16) / (k1 - k0));
        for (a = 0; a < NAXES; a++)
            c[a] = g ? c0[a] + mulfrac(c1[a] - c0[a], g) : c1[a];
        emit(c, 0);
    }
    if (f_stopping) {                 /* stopped short: on the whole count it reached */
        sent_round();
        for (a = 0; a < NAXES; a++)
            c[a] = sent[a];
    }
    emit(c, 1);
    if (dp_peek(DP_RDRY) != dry)
        seg_starved++;                /* the servo board waited for the planner */
    if (seg_wait())
        return stalled();
    for (settle = 0; settle < INPOS_TICKS; settle++) {
        if (servo_fault())
            return X_ERROR;
        for (a = 0; a < NAXES; a++) {
            int e = (int)dp_peekw(DP_AXIS + AX_SIZE * a + AX_FERR);
            if (e > inpos[a] || e < -inpos[a])
                break;
        }
        if (a == NAXES)
            break;
        wait_tick();
    }
    return r;
}

/* A refused or failed move: "MOVES: <text>: <name>". */
static int m_fail(text, name)
char *text;
char *name;
{
    int n = str_cat(exec_errbuf, str_cat(exec_errbuf, 0, m_cmd, 8), ": ", 10);
    n = str_cat(exec_errbuf, n, text, 70);
    if (*name)
        n = str_cat(exec_errbuf, n, ": ", 72);
    str_cat(exec_errbuf, n, name, 78);
    return x_fail(exec_errbuf);
}

/* The servo board stopped taking setpoints (E-stop, or it hung): the arm
 * stands where it was left; nothing more is sent. */
static int stalled()
{
    homed = 0;
    dp_poke(DP_SERVO, 0);
    return m_fail("the servo board stopped taking setpoints (E-stop?)", "");
}

/* Ready to move?  X_NEXT, or the error. */
static int motion_start(cmd, what)
char *cmd;
char *what;
{
    m_cmd = cmd;
    m_what = what;
    if (!homed)
        return m_fail("the arm is not homed (ZERO-RETURN first)", "");
    if (servo_fault())
        return X_ERROR;
    seg_stalled = 0;
    if (seg_wait())
        return stalled();
    sync_sent();
    runcom_grip();
    return X_NEXT;
}

/* A joint-interpolated move to the joints j (joint units). */
static int joint_move(j)
long *j;
{
    long d[NAXES], v[NAXES], acc[NAXES];
    int a, s = speed_pct();
    for (a = 0; a < NAXES; a++) {
        m_from[a] = sent[a];
        m_to[a] = to_counts(a, j[a]);
        d[a] = m_to[a] - m_from[a];
        v[a] = vmax100[a] * s / 100 + 1;
        acc[a] = amax100[a] * s * s / 10000 + 1;   /* s^2: the whole move slows by s */
    }
    if (mlib_plan(d, v, acc, NAXES))
        return m_fail("the move would take longer than 5 minutes", "");
    return follow(point_joint, 1);
}

/* The elbow the arm has now (J2 >= 0: righty), righty when it stands
 * straight (after ZERO-RETURN, J2 is within a hair of 0 either way). */
static int is_righty()
{
    return to_joint(1, sent[1]) > -10000L;
}

/* MOVE loc */
int motion_move(pose, name)
long *pose;
char *name;
{
    long j[NAXES];
    char *why;
    int r = motion_start("MOVE", name);
    if (r != X_NEXT)
        return r;
    why = pose_joints(pose, is_righty(), j, 1);
    if (why)
        return m_fail(why, name);
    return joint_move(j);
}

/* MOVES loc, and XMOVE loc, n (input n stops it). */
int motion_line(pose, name, input)
long *pose;
char *name;
int input;
{
    long d[3], v[3], acc[3], dx, dy, j4;
    char *why;
    int k, r = motion_start(input ? "XMOVE" : "MOVES", name), s = speed_pct();
    if (r != X_NEXT)
        return r;
    sent_joints(kin_joint);
    mlib_fk();
    l_righty = kin_joint[1] >= 0;
    l_j4 = j4 = kin_joint[3];
    for (k = 0; k < 4; k++) {
        l_from[k] = kin_pose[k];
        l_to[k] = pose[k];
    }
    /* the whole line checked before the arm moves: 32 points on it */
    for (k = 1; k <= 32; k++) {
        long f = k == 32 ? F_ONE : 2048L * k, c[NAXES];
        if (point_line(f, c))
            return m_fail("the straight line leaves the arm's reach", name);
        why = limits_check(kin_joint);
        if (why)
            return m_fail(why, name);
    }
    l_j4 = j4;                                     /* (the check moved it) */
    dx = (l_to[0] - l_from[0]) / 4;                /* in 0.04 mm, so that the squares fit */
    dy = (l_to[1] - l_from[1]) / 4;
    if (dx < 0)
        dx = -dx;
    if (dy < 0)
        dy = -dy;
    d[0] = (long)isqrt32((unsigned long)dx * dx + (unsigned long)dy * dy) * 4;
    d[1] = l_to[2] - l_from[2];
    d[2] = (l_to[3] - l_from[3]) * 6;              /* 0.01 deg: 5.6 of J4's counts */
    v[0] = LINE_V * s / 100 + 1;
    acc[0] = LINE_A * s * s / 10000 + 1;
    v[1] = vmax100[2] * s / 200 + 1;
    acc[1] = amax100[2] * s * s / 20000 + 1;
    v[2] = vmax100[3] * s / 100 + 1;
    acc[2] = amax100[3] * s * s / 10000 + 1;
    if (mlib_plan(d, v, acc, 3))
        return m_fail("the move would take longer than 5 minutes", "");
    motion_input = input;
    r = follow(point_line, 4);
    motion_input = 0;
    return r;
}

/* VPNT loc: a via point for the next MOVEP. */
int motion_via(pose, name)
long *pose;
char *name;
{
    int k;
    if (via_n == VIA_MAX)
        return x_fail("VPNT: more than 8 via points before MOVEP");
    for (k = 0; k < 4; k++)
        via_pose[via_n][k] = pose[k];
    via_name[via_n++] = name;
    return X_NEXT;
}

/* MOVEP loc: through the via points without stopping, on to loc: a
 * joint-space path through them, one profile over its whole length. */
int motion_path(pose, name)
long *pose;
char *name;
{
    long j[NAXES], d, len, top, v, acc;
    char *why;
    int i, a, righty, r = motion_start("MOVEP", name), n = via_n, s = speed_pct();
    via_n = 0;
    if (r != X_NEXT)
        return r;
    righty = is_righty();
    for (a = 0; a < NAXES; a++)
        p_joint[0][a] = sent[a];
    for (i = 0; i <= n; i++) {
        why = pose_joints(i < n ? via_pose[i] : pose, righty, j, 0);
        if (why)
            return m_fail(why, i < n ? via_name[i] : name);
        top = 0;
        for (a = 0; a < NAXES; a++) {
            p_joint[i + 1][a] = to_counts(a, j[a]);
            d = p_joint[i + 1][a] - p_joint[i][a];
            if (d < 0)
                d = -d;
            len = d * 100 / vmax100[a];          /* ticks x 100 at top speed */
            if (len > top)
                top = len;
        }
        p_len[i] = top + 1;
    }
    p_legs = n + 1;
    p_total = 0;
    for (i = 0; i < p_legs; i++)
        p_total += p_len[i];
    v = 100L * s / 100 + 1;
    acc = 4L * s * s / 10000 + 1;
    if (mlib_plan(&p_total, &v, &acc, 1))
        return m_fail("the move would take longer than 5 minutes", "");
    return follow(point_path, 1);
}

/* UP d / DOWN d: the quill alone, d x 0.1 mm. */
int motion_z(dz, name)
long dz;
char *name;
{
    long j[NAXES];
    char *why;
    int r = motion_start(name, "");
    if (r != X_NEXT)
        return r;
    sent_joints(j);
    j[2] += dz;
    why = limits_check(j);
    if (why)
        return m_fail(why, "");
    return joint_move(j);
}

/* READY: the quill up first, then the arm to the ready posture. */
int motion_ready()
{
    long j[NAXES];
    int r = motion_start("READY", ""), a;
    if (r != X_NEXT)
        return r;
    sent_joints(j);
    if (j[2] > 50) {
        j[2] = 0;
        r = joint_move(j);
        if (r != X_NEXT)
            return r;
    }
    for (a = 0; a < NAXES; a++)
        j[a] = ready_joint[a];
    return joint_move(j);
}

/* HERE loc: the arm's present pose into a location. */
void mcom_here(args)
char *args;
{
    char name[NAME_MAX + 1];
    char *p = skip_spaces(args);
    int n = 0;
    extern long kin_pose[];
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
