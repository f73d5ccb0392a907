/* RUN-COM -- command execution (the paper's Table 1): one executor per
 * command of Table 2, named as the paper names them.  Each gets its record
 * (exec_rec) and tells EXEC what next (exec.h).  The motion executors
 * hand their target to MCOM-30, which plans the move. */
#include "board.h"
#include "arm.h"
#include "io.h"
#include "conio.h"
#include "lang.h"
#include "exec.h"

#define REC exec_rec

int for_sp;
int gosub_sp;
int prog_speed;

static int for_var[FOR_DEPTH];
static unsigned for_limit[FOR_DEPTH];
static unsigned for_step[FOR_DEPTH];
static int for_line[FOR_DEPTH];
static int gosub_ret[GOSUB_DEPTH];
static unsigned char outputs;         /* the external outputs (8255 port B) */
static int grip_pending = -1;         /* OPEN / CLOSE: at the next motion */

void runcom_start()
{
        for_sp = 0;
    gosub_sp = 0;
    prog_speed = 100;
    via_n = 0;
    grip_pending = -1;
}

static void set_var(i, v)
int i;
unsigned v;
{
    put16(VAR(i) + VAR_VALUE, v);
    VAR(i)[VAR_SET] = 1;
    VAR_SEAL(i);
}

static int jump_label(idx)
int idx;
{
    int line = x_label_line(idx);
    if (!line)
        return x_fail("that label is on no line of the program");
    exec_target = line;
    return X_JUMP;
}

/* ---- program control ---- */
int for_ser()
{
    unsigned a, b, c = 1;
    int top;
    if (x_val(REC + 4, &a) || x_val(REC + 6, &b))
        return X_ERROR;
    if (REC[0] == 11 && x_val(REC + 8, &c))
        return X_ERROR;
    if (!c)
        return x_fail("FOR ... STEP 0 would never end");
    top = for_sp;
    if (for_sp && for_line[for_sp - 1] == exec_line)
        top = for_sp - 1;                      /* the same FOR again: its frame is reused */
    else if (for_sp == FOR_DEPTH)
        return x_fail("FOR loops nested deeper than 8");
    for_var[top] = REC[3];
    for_limit[top] = b;
    for_step[top] = c;
    for_line[top] = exec_line;
    for_sp = top + 1;
    set_var(REC[3], a);
    return X_NEXT;
}

int nxt_ser()
{
    int t = for_sp - 1;
    long v;
    if (t < 0 || for_var[t] != REC[3])
        return x_fail_name("NEXT without FOR ", VAR(REC[3]));
    v = (long)get16(VAR(REC[3]) + VAR_VALUE) + for_step[t];
    if (v <= (long)for_limit[t] && v <= (long)INT_MAX_LIT) {
        set_var(REC[3], (unsigned)v);
        exec_target = for_line[t] + 1;
        return X_JUMP;
    }
    for_sp--;
    return X_NEXT;
}

int gos_ser()
{
    if (gosub_sp == GOSUB_DEPTH)
        return x_fail("GOSUB nested deeper than 8");
    if (!x_label_line(REC[3]))
        return x_fail("GOSUB: that label is on no line of the program");
    gosub_ret[gosub_sp++] = exec_line + 1;
    return jump_label(REC[3]);
}

int rtn_ser()
{
    if (!gosub_sp)
        return x_fail("RETURN without GOSUB");
    exec_target = gosub_ret[--gosub_sp];
    return X_JUMP;
}

int got_ser()
{
    return jump_label(REC[3]);
}

int goa_ser()
{
    unsigned n;
    if (x_val(REC + 3, &n))
        return X_ERROR;
    if (n < 1 || n > (unsigned)exec_lines)
        return x_fail("GOTO(A): the program has no such line");
    exec_target = n;
    return X_JUMP;
}

int goi_ser()
{
    unsigned n;
    int i;
    char *var = VAR(REC[3]);
    if (!var[VAR_SET])
        return x_fail_name("no value yet in variable ", var);
    n = get16(var + VAR_VALUE);
    for (i = 0; i < NLABELS; i++)
        if (x_label_line(i) && get16(exec_image() + IMG_LABELS + 2 * i) == n)
            return jump_label(i);
    return x_fail_name("GOTO(I): no line carries the label held in ", var);
}

int if_ser()
{
    unsigned a, b;
    int hold = 0;
    if (x_val(REC + 3, &a) || x_val(REC + 6, &b))
        return X_ERROR;
    switch (REC[5]) {
    case 1: hold = a == b; break;
    case 2: hold = a != b; break;
    case 3: hold = a < b; break;
    case 4: hold = a > b; break;
    case 5: hold = a <= b; break;
    case 6: hold = a >= b; break;
    }
    return hold ? jump_label(REC[8]) : X_NEXT;
}

int stp_ser()
{
    return X_STOP;
}

int rem_ser()
{
    return X_NEXT;
}

int pau_ser()
{
    con_puts("PAUSE at line ");
    con_putdec(exec_line);
    con_puts(": RETURN goes on, ESC stops\n");
    return x_wait_return();
}

int dly_ser()
{
    unsigned t;
    if (x_val(REC + 3, &t))
        return X_ERROR;
    return x_wait_ticks(t);
}

int spd_ser()
{
    unsigned v;
    if (x_val(REC + 3, &v))
        return X_ERROR;
    if (v < 1 || v > 100)
        return x_fail("SPEED is 1..100 %");
    prog_speed = v;
    return X_NEXT;
}

/* ---- integers ---- */
int sei_ser()
{
    unsigned x, y;
    long r;
    if (x_val(REC + 4, &x))
        return X_ERROR;
    r = x;
    if (REC[0] == 10) {
        if (x_val(REC + 7, &y))
            return X_ERROR;
        switch (REC[6]) {
        case 1: r = (long)x + y; break;
        case 2: r = (long)x - y; break;
        case 3: r = (long)x * y; break;
        case 4:
            if (!y)
                return x_fail("SETI: division by zero");
            r = x / y;
            break;
        }
    }
    if (r < 0 || r > (long)INT_MAX_LIT)
        return x_fail("SETI: the result leaves 0..65485");
    set_var(REC[3], (unsigned)r);
    return X_NEXT;
}

/* ---- external I/O: 8 inputs on 8255 port A, 8 outputs on port B ---- */
static int io_number(p, neg, n)
unsigned char *p;
int *neg;
unsigned *n;
{
    *neg = p[0];
    if (x_val(p + 1, n))
        return -1;
    if (*n < 1 || *n > 8) {
        x_fail("external inputs and outputs are 1..8");
        return -1;
    }
    return 0;
}

int sig_ser()
{
    int neg;
    unsigned n;
    if (io_number(REC + 3, &neg, &n))
        return X_ERROR;
    if (neg)
        outputs &= ~(1 << (n - 1));
    else
        outputs |= 1 << (n - 1);
    outb(PPI_B, outputs);
    return X_NEXT;
}

int ifs_ser()
{
    int neg, on;
    unsigned n;
    if (io_number(REC + 3, &neg, &n))
        return X_ERROR;
    on = (inb(PPI_A) >> (n - 1)) & 1;
    return (neg ? !on : on) ? jump_label(REC[6]) : X_NEXT;
}

/* ---- locations ---- */
int set_ser()
{
    if (!loc_defined(REC[4]))
        return x_fail_name(loc_damaged(REC[4]) ? "SET: location damaged (LSET it again): "
                                               : "SET: location not set: ", LOC(REC[4]));
    mem_move(LOC(REC[3]) + LOC_POSE, LOC(REC[4]) + LOC_POSE, 16);
    LOC(REC[3])[LOC_FLAGS] = 1;
    LOC_SEAL(REC[3]);
    return X_NEXT;
}

int sht_ser()
{
    char *l = LOC(REC[3]);
    long p[3], xm, ym, r2;
    unsigned v;
    int k;
    if (!loc_defined(REC[3]))
        return x_fail_name(loc_damaged(REC[3]) ? "SHIFT: location damaged (LSET it again): "
                                               : "SHIFT: location not set: ", l);
    for (k = 0; k < 3; k++) {
        if (x_val(REC + 5 + 3 * k, &v))
            return X_ERROR;
        p[k] = get32(l + LOC_POSE + 4 * k) + (REC[4 + 3 * k] ? -10L : 10L) * v;
    }
    xm = p[0] / 100;
    ym = p[1] / 100;
    r2 = xm * xm + ym * ym;
    if (r2 > ARM_REACH_MAX_MM * ARM_REACH_MAX_MM || r2 < ARM_REACH_MIN_MM * ARM_REACH_MIN_MM ||
        p[2] < ARM_Z_MIN || p[2] > ARM_Z_MAX)
        return x_fail_name("SHIFT would take it out of the workspace: ", l);
    for (k = 0; k < 3; k++)
        put32(l + LOC_POSE + 4 * k, p[k]);
    LOC_SEAL(REC[3]);
    return X_NEXT;
}

/* ---- the servo board ---- */
int gan_ser()
{
    unsigned axis, kp, ki, kd;
    int block;
    if (x_val(REC + 3, &axis) || x_val(REC + 5, &kp) || x_val(REC + 7, &ki) || x_val(REC + 9, &kd))
        return X_ERROR;
    if (axis < 1 || axis > 4)
        return x_fail("GAIN: axes are 1..4 (J1, J2, Z, J4)");
    if (kp > 127 || kd > 127 || ki > 8)
        return x_fail("GAIN: kp and kd are 0..127, ki 0..8");
    block = DP_AXIS + AX_SIZE * (axis - 1);
    dp_poke(block + AX_KP, kp);
    dp_poke(block + AX_KI, ki);
    dp_poke(block + AX_KD, kd);
    return X_NEXT;
}

/* ---- the gripper: its valve is switched by the servo board (DP_GRIP) ---- */
static void valve(closed)
int closed;
{
    dp_poke(DP_GRIP, closed);
}

int opi_ser()
{
    valve(0);
    return X_NEXT;
}

int cli_ser()
{
    valve(1);
    return X_NEXT;
}

int opa_ser()
{
    grip_pending = 0;
    return X_NEXT;
}

int cls_ser()
{
    grip_pending = 1;
    return X_NEXT;
}

/* OPEN / CLOSE: the valve moves as the next motion starts (MCOM-30). */
void runcom_grip()
{
    if (grip_pending >= 0)
        valve(grip_pending);
    grip_pending = -1;
}

/* ---- motion (MCOM-30 plans it, the servo board moves it) ---- */

/* The pose of the record's location operand (REC[3]), or -1 (with the
 * error) if it has none. */
static long pose[4];

static int target()
{
    int k;
    if (!loc_defined(REC[3])) {
        x_fail_name(loc_damaged(REC[3]) ? "location damaged (LSET it again): " : "location not set: ",
                    LOC(REC[3]));
        return -1;
    }
    for (k = 0; k < 4; k++)
        pose[k] = get32(LOC(REC[3]) + LOC_POSE + 4 * k);
    return 0;
}

int mov_ser() { return target() ? X_ERROR : motion_move(pose, LOC(REC[3])); }
int mvs_ser() { return target() ? X_ERROR : motion_line(pose, LOC(REC[3]), 0); }
int vpt_ser() { return target() ? X_ERROR : motion_via(pose, LOC(REC[3])); }
int mvp_ser() { return target() ? X_ERROR : motion_path(pose, LOC(REC[3])); }

int mvt_ser()
{
    unsigned n;
    if (target() || x_val(REC + 4, &n))
        return X_ERROR;
    if (n < 1 || n > 8)
        return x_fail("XMOVE: external inputs are 1..8");
    return motion_line(pose, LOC(REC[3]), (int)n);
}

int rdy_ser()
{
    return motion_ready();
}

static int z_move(sign, what)
int sign;
char *what;
{
    unsigned d;
    if (x_val(REC + 3, &d))
        return X_ERROR;
    return motion_z(sign * 10L * d, what);        /* 0.1 mm -> 0.01 mm */
}

int up_ser()  { return z_move(-1, "UP"); }
int dwn_ser() { return z_move(1, "DOWN"); }

/* GETP loc: where the arm is, from its encoders. */
int get_ser()
{
    int k;
    if (!homed)
        return x_fail("GETP: the arm is not homed (ZERO-RETURN first)");
    arm_pose();
    for (k = 0; k < 4; k++)
        put32(LOC(REC[3]) + LOC_POSE + 4 * k, kin_pose[k]);
    LOC(REC[3])[LOC_FLAGS] = 1;
    LOC_SEAL(REC[3]);
    return X_NEXT;
}

/* The executors by token (Table 2). */
struct executor {
    int token;
    int (*run)();
};

/* Table 2, from tokens.h (commands.h is generated from it). */
static struct executor executors[] = {
    EXECUTOR_TABLE
};

int run_record(rec)
unsigned char *rec;
{
    int i;
    for (i = 0; executors[i].token; i++)
        if (executors[i].token == rec[1])
            return (*executors[i].run)();
    return x_fail("a record with an unknown token (a corrupt program?)");
}
