/* MCOM-10 -- monitor-mode command execution (the paper's Table 1):
 * SPEED, the location commands LDIR, LSET, LDELETE, the soft limits
 * LLIMIT / ULIMIT, and the program directory FDIR / FDEL. */
#include "board.h"
#include "arm.h"
#include "io.h"
#include "conio.h"
#include "lang.h"

#define REACH_MIN ARM_REACH_MIN_MM     /* arm.h: |L1 - L2| */
#define REACH_MAX ARM_REACH_MAX_MM     /* L1 + L2 */

static char *axis_name[NAXES] = AXIS_NAMES;
static long mech[2 * NAXES] = ARM_LIMITS;   /* lower, upper per axis, 0.01 units (arm.h) */

/* "lo..hi" of whole units from 0.01 units. */
static void put_range(lo, hi)
long lo;
long hi;
{
    put_fixed(lo / 100, 0);
    con_puts("..");
    put_fixed(hi / 100, 0);
}
static char *axis_unit[4] = {"deg", "deg", "mm", "deg"};

/* A name for a monitor command: letters only, at most 5. */
static int monitor_name(pp, out, what)
char **pp;
char *out;
char *what;
{
    char *p = skip_spaces(*pp);
    int n = 0;
    if (!is_letter(*p)) {
        con_puts("? ");
        con_puts(what);
        con_puts(": expected a name (letters only)\n");
        return -1;
    }
    while (is_letter(*p) || is_digit(*p)) {
        if (is_digit(*p)) {
            con_puts("? ");
            con_puts(what);
            con_puts(": a name is letters only: no digits\n");
            return -1;
        }
        if (n == NAME_MAX) {
            con_puts("? ");
            con_puts(what);
            con_puts(": a name has at most 5 letters\n");
            return -1;
        }
        out[n++] = *p++;
    }
    out[n] = 0;
    if (is_keyword(out)) {
        con_puts("? ");
        con_puts(what);
        con_puts(": expected a name, not the keyword ");
        con_puts(out);
        con_puts("\n");
        return -1;
    }
    *pp = p;
    return 0;
}

/* Set location `name` (found, or given a free slot) to pose p (x, y, z in
 * 0.01 mm, roll in 0.01 deg).  0, or -1 with the reason printed. */
int loc_store(name, p, cmd)
char *name;
long *p;
char *cmd;
{
    int i = loc_find(name), k;
    for (k = 0; k < 4; k++)
        kin_pose[k] = p[k];
    if (mlib_ik(1)) {                    /* HERE, T, RECORD with the elbow straight: */
        con_puts("? ");                  /* a pose MOVE could not go back to */
        con_puts(cmd);
        con_puts(": the arm stands at the edge of its reach (the elbow straight); MOVE could not "
                 "return there: nothing stored (bend the elbow a little first)\n");
        return -1;
    }
    if (i < 0) {
        for (i = 0; i < NLOCS; i++)
            if (!LOC(i)[0])
                break;
        if (i == NLOCS) {
            con_puts("? ");
            con_puts(cmd);
            con_puts(": the location table is full (50)\n");
            return -1;
        }
    }
    st_begin(ST_LOCS + i * LOC_SIZE, LOC_SIZE);     /* (a power cut: the old entry or the new) */
    if (loc_find(name) != i) {
        mem_set(LOC(i), 0, LOC_SIZE);
        str_cat(LOC(i), 0, name, NAME_MAX);   /* NUL padded (not what follows the NUL in `name`) */
    }
    for (k = 0; k < 4; k++)
        put32(LOC(i) + LOC_POSE + 4 * k, p[k]);
    LOC(i)[LOC_FLAGS] = 1;                   /* (defined; a damaged mark goes) */
    LOC_SEAL(i);
    st_end();
    return 0;
}

/* A command whose one argument is a name: 0, or -1 with the reason printed. */
static int single_name(args, out, what)
char *args;
char *out;
char *what;
{
    char *p = args;
    if (monitor_name(&p, out, what))
        return -1;
    if (!at_end(p)) {
        con_puts("? ");
        con_puts(what);
        con_puts(": one name only\n");
        return -1;
    }
    return 0;
}

void mcom_speed(args)
char *args;
{
    long v;
    char *p = args;
    if (at_end(p)) {
        con_puts("SPEED ");
        con_putdec((unsigned char)store[ST_SPEED]);
        con_puts(" %\n");
        return;
    }
    if (parse_fixed(&p, &v, 0) || !at_end(p) || v < 1 || v > 100) {
        con_puts("? SPEED n: n is 1..100 (%)\n");
        return;
    }
    speed_set((int)v);
    con_puts("SPEED ");
    put_long(v);
    con_puts(" %\n");
}

static void put_col(v, unit)
long v;
char *unit;
{
    long a = v < 0 ? -v : v;
    if (a < 100000L)
        con_putc(' ');
    if (a < 10000L)
        con_putc(' ');
    if (a < 1000L)
        con_putc(' ');
    con_putc(v < 0 ? '-' : ' ');
    put_fixed(a, 2);
    con_puts(unit);
}

/* A location's joints (the right-handed elbow, as MOVE takes when the arm
 * stands straight), beside its pose in LDIR. */
static void ldir_joints(pose)
char *pose;
{
    int k;
    for (k = 0; k < 4; k++)
        kin_pose[k] = get32(pose + 4 * k);
    if (mlib_ik(1)) {
        con_puts("(out of reach)\n");
        return;
    }
    con_puts("J1");
    put_col(kin_joint[0] / 100, " deg  J2");
    put_col(kin_joint[1] / 100, " deg  Z");
    put_col(kin_joint[2], " mm  J4");
    put_col(kin_joint[3] / 100, " deg\n");
}

void mcom_ldir(args)
char *args;
{
    int i, n = 0;
    char *l;
    if (!at_end(args)) {
        con_puts("? LDIR takes no arguments\n");
        return;
    }
    for (i = 0; i < NLOCS; i++) {
        l = LOC(i);
        if (!l[0])
            continue;
        n++;
        con_puts(l);
        con_puts("      " + str_len(l));
        if (loc_damaged(i)) {
            con_puts("(damaged: its check failed at power-on; LSET it again)\n");
            continue;
        }
        if (!loc_defined(i)) {
            con_puts("(named in a program, not yet set)\n");
            continue;
        }
        con_puts("X");
        put_col(get32(l + LOC_POSE), " mm  Y");
        put_col(get32(l + LOC_POSE + 4), " mm  Z");
        put_col(get32(l + LOC_POSE + 8), " mm  R");
        put_col(get32(l + LOC_POSE + 12), " deg   ");
        ldir_joints(l + LOC_POSE);
    }
    if (!n)
        con_puts("no locations\n");
}

/* LSET loc = x, y, z, r   (mm and degrees, signed, two decimals) */
void mcom_lset(args)
char *args;
{
    char name[NAME_MAX + 1];
    char *p = args;
    long v[4];
    int k;
    int i;
    if (monitor_name(&p, name, "LSET loc = x, y, z, r"))
        return;
    p = skip_spaces(p);
    if (*p != '=') {
        con_puts("? LSET loc = x, y, z, r: expected '=' after the name\n");
        return;
    }
    p++;
    for (i = 0; i < 4; i++) {
        if (i) {
            p = skip_spaces(p);
            if (*p != ',') {
                con_puts("? LSET loc = x, y, z, r: expected four numbers, ',' between\n");
                return;
            }
            p++;
        }
        if (parse_fixed(&p, &v[i], 2)) {
            con_puts("? LSET loc = x, y, z, r: expected a number (mm or degrees, two decimals)\n");
            return;
        }
    }
    if (!at_end(p)) {
        con_puts("? LSET: unexpected text after the roll angle\n");
        return;
    }
    for (k = 0; k < 4; k++)
        kin_pose[k] = v[k];
    if (mlib_ik(1)) {                    /* (MOVE's own test, to the hundredth of a mm: not rounded in) */
        con_puts("? LSET: x, y out of reach: the arm covers ");
        put_range(REACH_MIN * 100, REACH_MAX * 100);
        con_puts(" mm from its axis\n");
        return;
    }
    if (v[2] < mech[2 * AXIS_Z] || v[2] > mech[2 * AXIS_Z + 1]) {
        con_puts("? LSET: z is the quill's travel, ");
        put_range(mech[2 * AXIS_Z], mech[2 * AXIS_Z + 1]);
        con_puts(" mm\n");
        return;
    }
    if (v[3] < mech[2 * AXIS_J4] || v[3] > mech[2 * AXIS_J4 + 1]) {
        con_puts("? LSET: the roll is ");
        put_range(mech[2 * AXIS_J4], mech[2 * AXIS_J4 + 1]);
        con_puts(" deg\n");
        return;
    }
    if (loc_store(name, v, "LSET"))
        return;
    con_puts(name);
    con_puts(" set\n");
}

/* Location i no longer set (LDELETE, TEACH's DELETE).  Records in stored
 * programs refer to the name by its index: it keeps its slot while one
 * does (MCOM-20's store_sweep frees it otherwise). */
void loc_unset(i)
int i;
{
    st_begin(ST_LOCS + i * LOC_SIZE, LOC_SIZE);
    LOC(i)[LOC_FLAGS] = 0;
    mem_set(LOC(i) + LOC_POSE, 0, 16);
    LOC_SEAL(i);
    st_end();
}

void mcom_ldelete(args)
char *args;
{
    char name[NAME_MAX + 1];
    int i;
    if (single_name(args, name, "LDELETE loc"))
        return;
    i = loc_find(name);
    if (i < 0 || !(loc_defined(i) || loc_damaged(i))) {
        con_puts("? LDELETE: no location ");
        con_puts(name);
        con_puts("\n");
        return;
    }
    loc_unset(i);
    store_sweep();                  /* its slot is free again unless a stored program names it */
    con_puts(name);
    con_puts(" deleted\n");
}

static void list_limits()
{
    int a;
    for (a = 0; a < 4; a++) {
        con_putdec(a + 1);
        con_puts(" ");
        con_puts(axis_name[a]);
        con_puts(a == 2 ? "   lower" : "  lower");
        put_col(get32(LIM(a)), " ");
        con_puts(axis_unit[a]);
        con_puts("  upper");
        put_col(get32((LIM(a) + 4)), " ");
        con_puts(axis_unit[a]);
        con_puts("\n");
    }
}

/* LLIMIT axis, value / ULIMIT axis, value; alone: the table. */
void mcom_limit(args, upper)
char *args;
int upper;
{
    long axis, v, lo, hi;
    char *p = args;
    char *cmd = upper ? "ULIMIT" : "LLIMIT";
    if (at_end(p)) {
        list_limits();
        return;
    }
    if (parse_fixed(&p, &axis, 0) || axis < 1 || axis > 4) {
        con_puts("? ");
        con_puts(cmd);
        con_puts(" axis, value: axis is 1..4 (J1, J2, Z, J4)\n");
        return;
    }
    p = skip_spaces(p);
    if (*p != ',' || (p++, parse_fixed(&p, &v, 2)) || !at_end(p)) {
        char *q = skip_spaces(args);
        while (*q && *q != ',')
            q++;
        q = *q ? skip_spaces(q + 1) : q;
        con_puts("? ");
        con_puts(cmd);
        con_puts(is_digit(*q) || *q == '-' || *q == '+' || *q == '.'
                 ? " axis, value: the value is not a number the axis can take (degrees or mm, at most two decimals)\n"
                 : " axis, value: expected ', value' (degrees or mm, two decimals)\n");
        return;
    }
    lo = get32(LIM((int)(axis - 1)));
    hi = get32((LIM((int)(axis - 1)) + 4));
    {
        long mlo = mech[2 * (int)(axis - 1)], mhi = mech[2 * (int)(axis - 1) + 1];
        if (v < mlo || v > mhi) {
            con_puts("? ");
            con_puts(cmd);
            con_puts(": beyond the axis' mechanical range (");
            put_fixed(mlo, 2);
            con_puts("..");
            put_fixed(mhi, 2);
            con_puts(")\n");
            return;
        }
    }
    if (upper ? v <= lo : v >= hi) {
        con_puts("? ");
        con_puts(cmd);
        con_puts(": the lower limit must stay below the upper\n");
        return;
    }
    st_begin(ST_LIMITS + (int)(axis - 1) * LIM_SIZE, LIM_SIZE);
    put32(LIM((int)(axis - 1)) + (upper ? 4 : 0), v);
    lim_seal((int)(axis - 1));
    st_end();
    list_limits();
}

void mcom_fdir(args)
char *args;
{
    int i, n = 0;
    unsigned used = 0;
    if (!at_end(args)) {
        con_puts("? FDIR takes no arguments\n");
        return;
    }
    for (i = 0; i < NPROGS; i++) {
        char *d = DIRENT(i);
        if (!d[0])
            continue;
        n++;
        con_puts(d);
        con_puts("      " + str_len(d));
        con_count(get16(d + DIR_LINES), "line");
        con_puts(get16(d + DIR_LINES) == 1 ? "   " : "  ");
        con_putdec(get16(d + DIR_BYTES));
        con_puts(" bytes\n");
        used += get16(d + DIR_BYTES);
    }
    if (!n)
        con_puts("no programs\n");
    con_putdec(HEAP_END - ST_HEAP - used);
    con_puts(" bytes free\n");
}

void mcom_fdel(args)
char *args;
{
    char name[NAME_MAX + 1];
    int i;
    if (single_name(args, name, "FDEL name"))
        return;
    i = prog_find(name);
    if (i < 0) {
        con_puts("? FDEL: no program ");
        con_puts(name);
        con_puts("\n");
        return;
    }
    prog_delete(i);
    store_sweep();
    con_puts(name);
    con_puts(" deleted\n");
}
