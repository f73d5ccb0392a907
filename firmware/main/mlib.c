/* MLIB-C -- algorithms and arithmetic (the paper's Table 1).  For now the
 * number formats of the monitor (signed fixed-point decimals), byte order
 * helpers and memory moves; kinematics and path planning join it with
 * execution mode. */
#include "arm.h"
#include "io.h"
#include "conio.h"
#include "lang.h"

unsigned get16(p)
char *p;
{
    return (unsigned char)p[0] | (unsigned)(unsigned char)p[1] << 8;
}

void put16(p, v)
char *p;
unsigned v;
{
    p[0] = v & 0xFF;
    p[1] = v >> 8;
}

long get32(p)
char *p;
{
    return (long)get16(p) | (long)get16(p + 2) << 16;
}

void put32(p, v)
char *p;
long v;
{
    put16(p, (unsigned)(v & 0xFFFFL));
    put16(p + 2, (unsigned)((v >> 16) & 0xFFFFL));
}

/* Overlapping moves, either way. */
void mem_move(dst, src, n)
char *dst;
char *src;
int n;
{
    if (dst < src)
        while (n-- > 0)
            *dst++ = *src++;
    else {
        dst += n;
        src += n;
        while (n-- > 0)
            *--dst = *--src;
    }
}

void mem_set(dst, c, n)
char *dst;
int c;
int n;
{
    while (n-- > 0)
        *dst++ = c;
}

/* Append s to buf at n, stopping at n = max; buf stays terminated.
 * Returns the new length: messages are built from pieces with it. */
int str_cat(buf, n, s, max)
char *buf;
int n;
char *s;
int max;
{
    while (*s && n < max)
        buf[n++] = *s++;
    buf[n] = 0;
    return n;
}

/* The one string compare: 1 if a and b are the same string. */
int str_eq(a, b)
char *a;
char *b;
{
    while (*a && *a == *b)
        a++, b++;
    return *a == *b;
}

int str_len(s)
char *s;
{
    int n = 0;
    while (*s++)
        n++;
    return n;
}

/* A signed decimal with at most `decimals` digits after the point, scaled:
 * "-12.5" with 2 decimals is -1250.  Returns 0, or -1 if it is not one. */
int parse_fixed(pp, out, decimals)
char **pp;
long *out;
int decimals;
{
    char *p = skip_spaces(*pp);
    int neg = 0, digits = 0, d = 0;
    long v = 0;
    if (*p == '-' || *p == '+')
        neg = *p++ == '-';
    while (is_digit(*p)) {
        if (v > 9999999L)
            return -1;
        v = v * 10 + (*p++ - '0');
        digits++;
    }
    if (*p == '.') {
        p++;
        while (is_digit(*p)) {
            if (d == decimals)
                return -1;
            v = v * 10 + (*p++ - '0');
            d++;
            digits++;
        }
    }
    if (!digits)
        return -1;
    while (d++ < decimals)
        v *= 10;
    *out = neg ? -v : v;
    *pp = p;
    return 0;
}

void put_long(v)
long v;
{
    put_fixed(v, 0);
}

/* A scaled value as decimal text into buf (at least 14 bytes), NUL
 * ended: fixed_text(buf, -1250, 2) gives "-12.50"; returns its length.
 * (The console's put_fixed and the pendant's display both use it.) */
int fixed_text(buf, v, decimals)
char *buf;
long v;
int decimals;
{
    char digits[12];
    int i = 0, n = 0;
    if (v < 0) {
        buf[n++] = '-';
        v = -v;
    }
    do {
        digits[i++] = '0' + (int)(v % 10);
        v /= 10;
    } while (v || i <= decimals);
    while (i) {
        if (i == decimals)
            buf[n++] = '.';
        buf[n++] = digits[--i];
    }
    buf[n] = 0;
    return n;
}

/* A scaled value on the console: put_fixed(-1250, 2) prints -12.50. */
void put_fixed(v, decimals)
long v;
int decimals;
{
    char buf[14];
    fixed_text(buf, v, decimals);
    con_puts(buf);
}

/* ---- kinematics ---------------------------------------------------------
 * The SCARA's arm plane: J1 at the origin, links L1 = ARM_LINK1_MM and L2
 * = ARM_LINK2_MM (arm.h, from sim/params.py).  Fixed point throughout (the 8086 has no floating point): lengths in
 * 1/50 mm inside the inverse kinematics (the finest unit whose squares of
 * the reach still fit 32 bits), 0.01 mm at the interface; angles in 0.0001
 * degree.
 *
 * Inverse kinematics by half-angle formulas that stay well conditioned
 * over the whole workspace (ARM_REACH_MIN_MM..ARM_REACH_MAX_MM):
 *   A = (L1+L2)^2 - r^2,  B = r^2 - (L1-L2)^2,  u = sqrt A,  w = sqrt B
 *   J2 = +-2 atan(u / w)
 *   phi = atan(2uw / (4 L1^2 + B - A))   (the angle at J1 between r and L1)
 *   J1 = atan2(y, x) -+ phi
 * Forward kinematics from tables of sine (0.5 degree steps, interpolated).
 * tests/firmware/test_mlib.py holds both to a double-precision reference. */

#define KL1 (ARM_LINK1_MM * 50L)          /* L1 in 1/50 mm */
#define KL2 (ARM_LINK2_MM * 50L)
#define KREACH (KL1 + KL2)
#define PL1_8 (ARM_LINK1_MM * 100L / 8)   /* L1 in 0.01 mm, / 8 (the forward kinematics' products fit) */
#define PL2_8 (ARM_LINK2_MM * 100L / 8)
#define DEG90 900000L
#define DEG180 1800000L
#define DEG360 3600000L

extern long atan_tab[];       /* atan(i/256), 0.0001 deg (build/mlibtab.c) */
extern long sin_tab[];        /* sin(i x 0.5 deg) x 65536 */

long kin_pose[4];             /* x, y, z (0.01 mm), roll (0.01 deg) */
long kin_joint[4];            /* J1, J2 (0.0001 deg), Z (0.01 mm), J4 (0.0001 deg) */

/* The two inner loops are 8086 assembly (io.s): bcc's long arithmetic
 * goes through helper calls, ten times slower in a 20-step loop. */
#define isqrt isqrt32

/* atan(num / den) for 0 <= num <= den, den > 0: 0.0001 deg. */
static long atan_ratio(num, den)
unsigned long num;
unsigned long den;
{
    unsigned long q;
    int i, f;
    while (den >= 0x40000000L) {
        num >>= 1;
        den >>= 1;
    }
    q = frac20(num, den);            /* num / den with 20 fractional bits */
    i = (int)(q >> 12);
    f = (int)(q & 4095);
    if (i >= 256)
        return atan_tab[256];
    return atan_tab[i] + ((atan_tab[i + 1] - atan_tab[i]) * f + 2048) / 4096;
}

/* atan(a / b) in all four quadrants' worth of ratios, a, b >= 0. */
static long atan_pos(a, b)
unsigned long a;
unsigned long b;
{
    if (a <= b)
        return b ? atan_ratio(a, b) : 0L;
    return DEG90 - atan_ratio(b, a);
}

long mlib_atan2(y, x)
long y;
long x;
{
    long a = atan_pos((unsigned long)(y < 0 ? -y : y), (unsigned long)(x < 0 ? -x : x));
    if (x < 0)
        a = DEG180 - a;
    return y < 0 ? -a : a;
}

/* sin(a) x 65536, a in 0.0001 deg. */
long mlib_sin(a)
long a;
{
    int neg = 0, i;
    long f, v;
    a %= DEG360;
    if (a < 0)
        a += DEG360;
    if (a >= DEG180) {
        a -= DEG180;
        neg = 1;
    }
    if (a > DEG90)
        a = DEG180 - a;
    i = (int)(a / 5000);
    f = a % 5000;
    v = sin_tab[i];
    if (i < 180)
        v += ((sin_tab[i + 1] - sin_tab[i]) * f + 2500) / 5000;
    return neg ? -v : v;
}

long mlib_cos(a)
long a;
{
    return mlib_sin(a + DEG90);
}

/* 0.01 mm -> 1/50 mm, rounded. */
static long to_k(v)
long v;
{
    return (v + (v < 0 ? -1 : 1)) / 2;
}

/* kin_pose -> kin_joint.  righty: J2 >= 0.  0, or -1 out of reach. */
int mlib_ik(righty)
int righty;
{
    long x = to_k(kin_pose[0]), y = to_k(kin_pose[1]);
    unsigned long r2, u, w, num, den;
    long a, b, phi, th, j1, j2;
    if (x > KREACH || x < -KREACH || y > KREACH || y < -KREACH)
        return -1;
    r2 = (unsigned long)(x * x) + (unsigned long)(y * y);
    if (r2 > (unsigned long)((KL1 + KL2) * (KL1 + KL2)) || r2 < (unsigned long)((KL1 - KL2) * (KL1 - KL2)))
        return -1;
    a = (long)((unsigned long)((KL1 + KL2) * (KL1 + KL2)) - r2);
    b = (long)(r2 - (unsigned long)((KL1 - KL2) * (KL1 - KL2)));
    u = isqrt((unsigned long)a);
    w = isqrt((unsigned long)b);
    j2 = 2 * atan_pos(u, w);
    num = 2 * u * w;
    den = (unsigned long)(4 * KL1 * KL1);
    if (b >= a)
        den += (unsigned long)(b - a);
    else
        den -= (unsigned long)(a - b);
    phi = atan_pos(num, den);
    th = mlib_atan2(y, x);
    if (righty) {
        j1 = th - phi;
    } else {
        j1 = th + phi;
        j2 = -j2;
    }
    if (j1 > DEG180)
        j1 -= DEG360;
    if (j1 < -DEG180)
        j1 += DEG360;
    kin_joint[0] = j1;
    kin_joint[1] = j2;
    kin_joint[2] = kin_pose[2];
    kin_joint[3] = kin_pose[3] * 100 - j1 - j2;     /* roll = J1 + J2 + J4 */
    return 0;
}

/* kin_joint -> kin_pose. */
void mlib_fk()
{
    long j1 = kin_joint[0], j12 = kin_joint[0] + kin_joint[1];
    long x = PL1_8 * mlib_cos(j1) + PL2_8 * mlib_cos(j12);      /* 0.01 mm x 8192 */
    long y = PL1_8 * mlib_sin(j1) + PL2_8 * mlib_sin(j12);
    kin_pose[0] = (x + (x < 0 ? -4096 : 4096)) / 8192;
    kin_pose[1] = (y + (y < 0 ? -4096 : 4096)) / 8192;
    kin_pose[2] = kin_joint[2];
    kin_pose[3] = (j12 + kin_joint[3] + (j12 + kin_joint[3] < 0 ? -50 : 50)) / 100;
}

/* ---- path planning: a synchronized trapezoidal joint move -------------
 * Every joint starts and stops on the same ticks (10 ms): they share the
 * move's length T and its acceleration time Ta, each scaled to its own
 * distance, so all arrive together.  Ta is the longest any joint needs to
 * reach its top speed; T the longest any needs at its top speed, plus Ta.
 * The fraction of the move done at tick k (a 2^16 fraction):
 *   k <= Ta:          k^2 / (2 Ta (T - Ta))
 *   Ta <= k <= T-Ta:  (2k - Ta) / (2 (T - Ta))
 *   k >= T - Ta:      1 - (T - k)^2 / (2 Ta (T - Ta))                     */
int plan_T;                    /* the move's length, ticks */
int plan_Ta;                   /* its acceleration (and deceleration) time */


static long ceil_div(a, b)
long a;
long b;
{
    return (a + b - 1) / b;
}

/* d[]: counts to go per joint; vmax[], amax[]: counts per tick and per
 * tick^2 (already scaled by SPEED).  0, or -1 if a limit is not positive. */
int mlib_plan(d, vmax, amax, n)
long *d;
long *vmax;
long *amax;
int n;
{
    long ta = 1, t = 0, dist, ti;
    int i;
    for (i = 0; i < n; i++) {
        if (vmax[i] <= 0 || amax[i] <= 0)
            return -1;
        dist = d[i] < 0 ? -d[i] : d[i];
        if (dist && ceil_div(vmax[i], amax[i]) > ta)
            ta = ceil_div(vmax[i], amax[i]);
    }
    for (i = 0; i < n; i++) {
        dist = d[i] < 0 ? -d[i] : d[i];
        ti = ceil_div(dist, vmax[i]) + ta;
        if (dist && ti > t)
            t = ti;
    }
    if (t < 2 * ta)
        t = 2 * ta;
    if (t > 30000L)
        return -1;                               /* longer than 5 minutes: refused */
    plan_T = (int)t;
    plan_Ta = (int)ta;
    return 0;
}

/* The fraction done at tick k, 0..65535; call only for k < plan_T (at
 * plan_T the move is exactly done). */
unsigned mlib_profile(k)
int k;
{
    long t = plan_T, ta = plan_Ta, kk = k, den = 2 * ta * (t - ta);
    unsigned long f;
    if (kk <= ta)
        f = frac20((unsigned long)(kk * kk), (unsigned long)den);
    else if (kk <= t - ta)
        f = frac20((unsigned long)(2 * kk - ta), (unsigned long)(2 * (t - ta)));
    else
        f = 0x100000L - frac20((unsigned long)((t - kk) * (t - kk)), (unsigned long)den);
    f >>= 4;
    return f > 65535L ? 65535 : (unsigned)f;
}
