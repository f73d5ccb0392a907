/* MCOM-30, part 3: the motion commands (MOVE, MOVES, XMOVE, VPNT + MOVEP,
 * UP / DOWN, READY): each one's path as points for the planner's
 * `follow` (mcom30_plan.c). */
#include "board.h"
#include "arm.h"
#include "io.h"
#include "conio.h"
#include "lang.h"
#include "servo.h"
#include "exec.h"
#include "mcom30.h"

/* Top speeds, counts per 10 ms tick, and accelerations, per tick^2, at
 * 100 % (J1 90 deg/s, J2 120 deg/s, Z 250 mm/s, J4 180 deg/s; top speed
 * in 0.25 s); the straight line's: 300 mm/s, 1200 mm/s^2, in 0.01 mm. */
static long vmax100[NAXES] = {1000, 1067, 500, 1000};
static long amax100[NAXES] = {40, 43, 20, 40};
#define LINE_V 300L
#define LINE_A 12L
/* READY: the quill up, the elbow bent 90 degrees, the wrist square. */
static long ready_joint[NAXES] = {0L, 900000L, 0L, 0L};
static long m_from[NAXES], m_to[NAXES];       /* a joint move's ends, counts */
static long l_from[4], l_to[4];               /* a line's ends (pose units) */
static int l_righty;
static long l_j4;                             /* the wrist on the line, last tick */
#define VIA_MAX 8
static long via_pose[VIA_MAX][4];
static char *via_name[VIA_MAX];
static long p_len[VIA_MAX + 1];               /* MOVEP: each leg's length (ticks x 1000 at top speed) */
static long p_joint[VIA_MAX + 2][NAXES];      /* its corners, counts */
static int p_legs;
static long p_total;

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

/* A line that J2 cannot follow part-way: it passes the dead zone around
 * J1's axis, where the elbow would have to fold past its soft limit.  How
 * near it comes, to the mm: the cross product over the length, in 0.1 mm
 * (which fit in 32 bits where the products of a projection would not). */
static char zone_msg[64];
static char *dead_zone()
{
    long x0 = l_from[0] / 10, y0 = l_from[1] / 10, dx = l_to[0] / 10 - x0, dy = l_to[1] / 10 - y0;
    long cross = x0 * dy - y0 * dx, len = (long)isqrt32((unsigned long)(dx * dx + dy * dy));
    int n = str_cat(zone_msg, 0, "the line passes ", 63);
    n += fixed_text(zone_msg + n, ((cross < 0 ? -cross : cross) / (len ? len : 1) + 5) / 10, 0);
    str_cat(zone_msg, n, " mm from J1: J2 cannot fold so far", 63);
    return zone_msg;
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
            return m_fail(k < 32 && limit_axis == 1 ? dead_zone() : why, name);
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

