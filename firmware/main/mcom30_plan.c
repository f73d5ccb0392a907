/* MCOM-30, part 2: the planner behind every motion command.  A move is a
 * path of points (mcom30_move.c gives them), timed by MLIB-C's trapezoidal
 * profile, cut into the setpoint ring's segments with the feed-forward. */
#include "board.h"
#include "arm.h"
#include "io.h"
#include "conio.h"
#include "lang.h"
#include "servo.h"
#include "exec.h"
#include "mcom30.h"
#include "diag.h"

/* ---- motion --------------------------------------------------------------
 * A move is a path from where the setpoints stand to a target, a point on
 * it for every fraction f (0..65536) of the way; the planner (MLIB-C's
 * trapezoidal profile) gives f for every 10 ms tick, and each tick's
 * point becomes one segment of the setpoint ring: a step per axis for the
 * five servo ticks of it (the 8085 interpolates).  The steps are in 1/256
 * counts, so `sent256` keeps where the queued setpoints will be, and each
 * tick's step makes up what the last left over; the move's last segment,
 * one servo tick long, lands on the whole count. */

#define INPOS_TICKS 100               /* 1 s to settle in position, at most */
static int inpos[NAXES] = {40, 40, 20, 40};   /* counts: "arrived" */

long sent[NAXES];                     /* where the queued setpoints arrive, counts */
unsigned seg_starved;                 /* moves during which the setpoint ring ran dry */
static long sent256[NAXES];           /* the same in 1/256 counts */
static long last_step[NAXES];         /* the last segment's steps, 1/256 count per servo tick */
static unsigned ff_gain[NAXES][3] = FF_GAINS; /* KV, KA, KC: sim/arm.py, through board.h */

/* A long's two words (the 8086 is little-endian): signs and zero tests
 * without bcc's long-compare helpers, in the planner's every tick. */
#define HI(x) (((int *)&(x))[1])
#define LO(x) (((int *)&(x))[0])
static int stalled(void);
static char *m_cmd;                           /* the command, for messages */
static char *m_what;                          /* and its location's name */
int motion_input;                             /* XMOVE: the input that stops the move (1..8), or 0 */

/* The monitor's SPEED x the program's, %. */
int speed_pct()
{
    int s = (int)((long)(unsigned char)store[ST_SPEED] * prog_speed / 100);
    return s < 1 ? 1 : s;
}

/* Where the setpoints stand now (the ring idle), counts. */
void plan_sync()
{
    int a;
    for (a = 0; a < NAXES; a++) {
        sent[a] = axis_extend(a, dp_peekw(axis_block(a) + AX_SETPT));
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
 * that lands on it exactly: every move's, and TEACH's jog. */
void plan_emit(c, last)
long *c;
int last;
{
    long steps[NAXES], d;
    int ff[NAXES], a, any = 0;
    for (a = 0; a < NAXES; a++) {
        d = (c[a] << 8) - sent256[a];
        if (!(HI(d) | LO(d) | HI(last_step[a]) | LO(last_step[a]))) {
            steps[a] = 0;                 /* an axis that stands (the arithmetic below gives the same) */
            ff[a] = 0;
            continue;
        }
        steps[a] = last ? d : mulfrac(d, 13107);       /* d / 5 (what it leaves, the next takes up) */
        sent256[a] += last ? d : (steps[a] << 2) + steps[a];   /* (5 x, without bcc's long multiply) */
        ff[a] = last ? 0 : feed_forward(a, steps[a], steps[a] - last_step[a]);
        last_step[a] = last ? 0 : steps[a];
        any |= HI(d) | LO(d);
    }
    if (last)
        sent_round();                 /* (in a move only its end matters) */
    if (!last || any)
        seg_push(steps, ff, last ? 1 : 5);
}

/* The joints (joint units) within the soft limits?  0, or the message
 * (and which axis, and whether its upper limit, in limit_axis / limit_upper). */
static char limit_msg[48];
int limit_axis, limit_upper;
char *limits_check(j)
long *j;
{
    int a;
    long v, lo, hi;
    for (a = 0; a < NAXES; a++) {
        v = a == 2 ? j[a] : j[a] / 100;                        /* the store's 0.01 units */
        lo = get32(LIM(a));
        hi = get32((LIM(a) + 4));
        if (v < lo || v > hi) {
            limit_axis = a;
            limit_upper = v > hi;
            str_cat(limit_msg, str_cat(limit_msg, str_cat(limit_msg, 0, axis_names[a], 47),
                                       v < lo ? " would be below its lower" : " would be above its upper", 47),
                    " soft limit", 47);
            return limit_msg;
        }
    }
    return 0;
}

/* J4 within -180..180 degrees, or near `near` (a line keeps it continuous). */
long wrap_j4(j, near)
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
char *pose_joints(pose, righty, j, either)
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
void sent_joints(j)
long *j;
{
    int a;
    for (a = 0; a < NAXES; a++)
        j[a] = to_joint(a, sent[a]);
}

/* A fault (diag.h's word: code << 8 | part): the main board's own finding
 * (diag_fault), the servo board's (DP_FAULT: 10h x kind + axis + 1), or the
 * E-stop chain open; which part and why, and the arm is off now.  Every
 * fault is told once, where it is seen first: in a move, between a
 * program's lines, or at the console while it waits (main.c); and logged
 * then (ELOG). */
static int fault_told;                /* the fault last reported */

/* The fault standing now: the main board's finding first (it opened the
 * chain itself, so the chain alone would say E-stop), then DP_FAULT, then
 * the chain open (the 8255's PC4 reads 0) even before the servo board has
 * said so. */
static int fault_now()
{
    int f = dp_peek(DP_FAULT);
    if (diag_fault)
        return diag_fault;
    if (f)
        return FAULT_OF_DP(f);
    if (!(inb(PPI_C) & PPI_C_ESTOP))
        return FAULT_ESTOP << 8;
    return 0;
}

int servo_fault()
{
    int f = fault_now(), n, part = f & 15;
    if (!f)
        return 0;
    seg_flush();
    homed = 0;
    if (f != fault_told)
        elog_add(f);
    fault_told = f;
    if ((f >> 8) == FAULT_ESTOP)
        str_cat(exec_errbuf, 0, "E-stop: the chain is open; amplifiers off, brake on", 79);
    else {
        n = 0;
        if (f & PART_BANK) {
            n = str_cat(exec_errbuf, n, part == 1 ? "EPROM bank 1: " : "EPROM bank 2: ", 79);
        } else if (part) {
            n = str_cat(exec_errbuf, n, "servo fault on ", 79);
            n = str_cat(exec_errbuf, n, axis_names[part - 1 & 3], 79);
            n = str_cat(exec_errbuf, n, ": ", 79);
        }
        n = str_cat(exec_errbuf, n, fault_text(f >> 8), 79);
        str_cat(exec_errbuf, n, "; amplifiers off", 79);
    }
    exec_error = exec_errbuf;
    return 1;
}

/* A fault not told yet?  Then it is composed in exec_error. */
int servo_fault_new()
{
    int f = fault_now();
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
int follow(point, every)
int (*point)();
int every;
{
    long c[NAXES], c0[NAXES], c1[NAXES];
    unsigned g;
    int k, a, r = X_NEXT, k0 = 0, k1 = 0, dry = dp_peek(DP_RDRY), abort, input;
    runcom_grip();                   /* OPEN / CLOSE: with a motion that starts, not one refused */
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
        plan_emit(c, 0);
    }
    if (f_stopping) {                 /* stopped short: on the whole count it reached */
        sent_round();
        for (a = 0; a < NAXES; a++)
            c[a] = sent[a];
    }
    plan_emit(c, 1);
    if (dp_peek(DP_RDRY) != dry)
        seg_starved++;                /* the servo board waited for the planner */
    if (seg_wait())
        return stalled();
    if (motion_settle())
        return X_ERROR;
    return r;
}

/* Until every axis is in position (its following error within inpos),
 * at most INPOS_TICKS: 0, or -1 on a servo fault (in exec_error). */
int motion_settle()
{
    int settle, a, e;
    for (settle = 0; settle < INPOS_TICKS; settle++) {
        if (servo_fault())
            return -1;
        for (a = 0; a < NAXES; a++) {
            e = (int)dp_peekw(DP_AXIS + AX_SIZE * a + AX_FERR);
            if (e > inpos[a] || e < -inpos[a])
                break;
        }
        if (a == NAXES)
            break;
        wait_tick();
    }
    return 0;
}

/* A refused or failed move: "MOVES: <text>: <name>". */
int m_fail(text, name)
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
    if (servo_fault())                   /* (a fault that stopped it: that is the news) */
        return X_ERROR;
    return m_fail("the servo board stopped taking setpoints (E-stop?)", "");
}

/* Ready to move?  X_NEXT, or the error. */
int motion_start(cmd, what)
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
    plan_sync();
    return X_NEXT;
}

