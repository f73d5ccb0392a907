/* MCOM-30, teach mode's jog: the arm moved by the pendant's jog keys, one
 * setpoint segment every 10 ms tick through the planner's ring (as a
 * move's), ramped up and down; it stops short of the soft limits (and, in
 * world mode, of the edge of the reach) by looking ahead by the distance
 * it needs to stop.  Joint mode moves one axis; world mode the tool along
 * x, y, z or its roll, by the inverse kinematics, so that it goes
 * straight. */
#include "board.h"
#include "arm.h"
#include "io.h"
#include "conio.h"
#include "lang.h"
#include "servo.h"
#include "exec.h"
#include "mcom30.h"
#include "teach.h"

/* Jog top speeds a tick (10 ms), LOW / MED / HIGH.  Joint mode, joint
 * units: J1, J2 2, 10, 30 deg/s; Z 5, 25, 75 mm/s; J4 5, 20, 60 deg/s. */
static long jog_joint[NSPEEDS][NAXES] = {
    {200L, 200L, 5L, 500L}, {1000L, 1000L, 25L, 2000L}, {3000L, 3000L, 75L, 6000L}};
/* World mode, pose units: x, y 5, 25, 100 mm/s; z as Z; roll 5, 20, 60 deg/s. */
static long jog_world[NSPEEDS][4] = {
    {5L, 5L, 5L, 5L}, {25L, 25L, 25L, 20L}, {100L, 100L, 75L, 60L}};
#define J2_EDGE 50000L             /* world mode keeps the elbow 5 degrees from straight */

int t_dir;
long t_j[NAXES], t_pose[4];
char *t_why;
/* The jog under way: speed and distance along the axis and the ramp, in
 * 1/16 units a tick. */
static long t_v16, t_s16, t_a16, t_top16;
static long t_from[NAXES];         /* where it began: the joints (joint mode) or the pose */
static long t_lo[NAXES], t_hi[NAXES];   /* the soft limits in joint units (no division a tick) */
static long t_c[NAXES];            /* the counts of the last point sent */
#define STRETCH 3                  /* world mode: ticks a stretch */
static long t_next[STRETCH][NAXES]; /* the stretch's points, counts */
static int t_queued, t_qat;        /* how many, and the next to send */
static int t_righty;
static char t_whybuf[48];
#define LIMIT 1                    /* jog_point's answers */
#define REACH 2


/* Joints the jog may reach from the last point's (t_j)?  0, LIMIT (a
 * soft limit: which in limit_axis, limit_upper, as limits_check says) or
 * REACH (world mode: the elbow too near straight, where the tool's speed
 * would need the joints' to run away).  Only a step further out is
 * refused, so that an arm standing outside (limits changed under it) can
 * be jogged back in.  Joint mode looks at its one axis. */
static int jog_allowed(j)
long *j;
{
    int a, last = NAXES - 1;
    a = t_world ? 0 : t_axis;
    if (!t_world)
        last = a;
    for (; a <= last; a++)
        if ((j[a] > t_hi[a] && j[a] > t_j[a]) || (j[a] < t_lo[a] && j[a] < t_j[a])) {
            limit_axis = a;
            limit_upper = j[a] > t_hi[a];
            return LIMIT;
        }
    if (t_world && (t_righty ? j[1] < J2_EDGE && j[1] < t_j[1] : j[1] > -J2_EDGE && j[1] > t_j[1]))
        return REACH;
    return 0;
}

/* The joints `s` units along the jog's axis from where it began: 0, or
 * why not (jog_allowed's answers). */
static int jog_point(s, j)
long s;
long *j;
{
    int a;
    if (t_world) {
        for (a = 0; a < 4; a++)
            kin_pose[a] = t_from[a];
        kin_pose[t_axis] += s;
        if (mlib_ik(t_righty))
            return REACH;
        kin_joint[3] = wrap_j4(kin_joint[3], t_j[3]);
        for (a = 0; a < NAXES; a++)
            j[a] = kin_joint[a];
    } else {
        for (a = 0; a < NAXES; a++)
            j[a] = t_from[a];
        j[t_axis] += s;
    }
    return jog_allowed(j);
}

/* The jog must stop, and why: told on the console once the arm stands,
 * on the display at once ("J2 UPPER LIMIT", "EDGE OF REACH"). */
static void stop_for(why)
int why;
{
    char msg[PND_COLS + 1];
    if (why == LIMIT) {
        str_cat(t_whybuf, str_cat(t_whybuf, str_cat(t_whybuf, 0, axis_names[limit_axis], 40),
                                  limit_upper ? " at its upper" : " at its lower", 40), " soft limit", 40);
        t_why = t_whybuf;
        str_cat(msg, str_cat(msg, str_cat(msg, 0, axis_names[limit_axis], PND_COLS),
                             limit_upper ? " UPPER" : " LOWER", PND_COLS), " LIMIT", PND_COLS);
        say(msg);
    } else {
        t_why = "the edge of the arm's reach";
        say("EDGE OF REACH");
    }
    t_latch = t_dir;                     /* not this way again until the key is let go */
    t_key = 0;
}

/* Where the arm stands: t_j from the setpoints, t_pose from them. */
void jog_here()
{
    int a;
    sent_joints(t_j);
    for (a = 0; a < NAXES; a++)
        kin_joint[a] = t_j[a];
    mlib_fk();
    for (a = 0; a < 4; a++)
        t_pose[a] = kin_pose[a];
}

void jog_begin(dir)
int dir;
{
    int a;
    long top = t_world ? jog_world[t_speed][t_axis] : jog_joint[t_speed][t_axis];
    plan_sync();
    if (t_world) {
        jog_here();
        for (a = 0; a < 4; a++)
            t_from[a] = t_pose[a];
    } else {
        sent_joints(t_j);
        for (a = 0; a < NAXES; a++)
            t_from[a] = t_j[a];
    }
    t_righty = t_j[1] >= 0;
    for (a = 0; a < NAXES; a++) {
        t_lo[a] = get32(LIM(a));            /* the store's 0.01 units */
        t_hi[a] = get32((LIM(a) + 4));
        if (a != 2) {
            t_lo[a] *= 100;
            t_hi[a] *= 100;
        }
        t_c[a] = to_counts(a, t_j[a]);
    }
    t_dir = dir;
    t_top16 = top * 16;
    t_a16 = top;                         /* top speed in 16 ticks */
    t_v16 = t_s16 = 0;
    t_queued = t_qat = 0;
    say("");
}

/* The jog has come to a stand: land on the whole count, wait for it,
 * and tell what stopped it. */
static void jog_end()
{
    plan_emit(t_c, 1);                   /* (it reads the counts, never writes them) */
    seg_wait();
    t_dir = 0;
    if (t_why) {
        con_puts("TEACH: ");
        con_puts(t_why);
        con_puts("; the jog stopped\n");
        t_why = 0;
    }
}

/* The speed a tick later: up towards the top while `go`, else down. */
static long next_speed(v, go)
long v;
int go;
{
    if (go)
        return v + t_a16 > t_top16 ? t_top16 : v + t_a16;
    return v > t_a16 ? v - t_a16 : 0;
}

/* One stretch of the jog, a segment a tick: one tick in joint mode;
 * STRETCH ticks in world mode, where the inverse kinematics (5 ms of the
 * 8086's 10 ms tick) solves the stretch's end and the ticks between take
 * the counts that far along the way (a chord of at most 3 mm: far under a
 * micrometre off the straight line).  Before it speeds up again it looks
 * ahead: the joints extrapolated by the distance a stop from the next
 * speed would take must stay inside, or it begins to slow down now. */
void jog_stretch()
{
    long j[NAXES], c0[NAXES], v[STRETCH], sum, s, ahead, r16, part;
    unsigned g;
    int a, k, n, why, go = t_key == t_dir && !t_why;
    if (t_qat < t_queued) {              /* a tick of the stretch under way */
        plan_emit(t_next[t_qat++], 0);
        return;
    }
    v[0] = next_speed(t_v16, go);
    if (!v[0]) {
        jog_end();
        return;
    }
    sum = v[0];
    n = 1;
    if (t_world)
        for (; n < STRETCH; n++) {
            v[n] = next_speed(v[n - 1], go);
            if (!v[n])
                break;
            sum += v[n];
        }
    s = t_dir > 0 ? t_s16 + sum : t_s16 - sum;
    why = jog_point(s >> 4, j);
    if (why) {                           /* (the look-ahead missed it: stop here) */
        stop_for(why);
        t_v16 = 0;
        jog_end();
        return;
    }
    if (go) {
        ahead = next_speed(v[n - 1], 1);
        ahead = ahead * (ahead / t_a16 + 1) >> 1;
        if (t_world) {                   /* the joints' speeds, extrapolated */
            r16 = ahead * 16 / sum;
            for (a = 0; a < NAXES; a++)
                c0[a] = j[a] + ((j[a] - t_j[a]) * r16 >> 4);
        } else                           /* the one axis: exactly */
            c0[t_axis] = j[t_axis] + (t_dir > 0 ? ahead >> 4 : -(ahead >> 4));
        why = jog_allowed(c0);
        if (why)
            stop_for(why);
    }
    t_v16 = v[n - 1];
    t_s16 = s;
    for (a = 0; a < NAXES; a++) {
        c0[a] = t_c[a];                  /* where the last stretch ended */
        if (j[a] != t_j[a])
            t_c[a] = to_counts(a, j[a]); /* (the joints that stand keep their counts) */
        t_j[a] = j[a];
    }
    if (t_world)
        t_pose[t_axis] = t_from[t_axis] + (s >> 4);
    part = 0;
    for (k = 0; k < n - 1; k++) {        /* the ticks on the way */
        part += v[k];
        g = (unsigned)((part << 16) / sum);
        for (a = 0; a < NAXES; a++)
            t_next[k][a] = c0[a] + mulfrac(t_c[a] - c0[a], g);
    }
    for (a = 0; a < NAXES; a++)
        t_next[n - 1][a] = t_c[a];
    t_queued = n;
    t_qat = 1;
    plan_emit(t_next[0], 0);
}
