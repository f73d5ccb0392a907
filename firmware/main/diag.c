/* DIAG, part 1 (docs/faults.md): what the main board watches itself, how
 * a fault stops the arm, and the fault log in the CMOS store.
 *
 * The servo board watches the axes (its monitors: servo_fg.asm) and the
 * main board's heartbeat; this board watches the servo board's heartbeat
 * (DP_TICKS must move while the E-stop chain is closed), its own EPROMs
 * (a checksum over both banks, a little every tick), the CMOS battery's
 * comparator and the console line's framing errors.  A stopping finding
 * opens the E-stop chain through the trip relay (PC0): the amplifiers'
 * supply goes in hardware, whatever the servo board is doing, and the
 * brake line drops.  Every fault, wherever found, goes into the log with
 * the time since power-on, the program running and its line. */
#include "board.h"
#include "io.h"
#include "conio.h"
#include "lang.h"
#include "mcom20.h"
#include "exec.h"
#include "servo.h"
#include "main.h"
#include "mlib.h"
#include "mcom30.h"
#include "diag.h"

#define HB_TICKS     2            /* 10 ms ticks the servo board's count may stand: 20-30 ms */
#define HB_GRACE     3            /* and more as the chain closes: the servo board starts afresh (WARM) */
#define ROM_CHUNK    32           /* EPROM bytes summed a tick: both banks in 41 s (1 % of the 8086) */
#define NOISE_ERRORS 3            /* framing errors within NOISE_WINDOW: noise on the line */
#define NOISE_WINDOW 100          /* ticks (1 s) */
#define NOISE_QUIET  6000         /* ticks (60 s) without one before noise is told again */
#define HOME_MARGIN  200L         /* counts either side of a home edge where its switch may read either way */
#define HOME_LOOKS   3            /* and looks running (an axis every 4 ticks: 80-120 ms) it must: the 8085
                                   * reads the switches in its foreground, a tick or more behind the count,
                                   * and an axis crossing its edge at speed moves hundreds of counts a tick */

static char *fault_texts[NFAULT_CODES + 1] = FAULT_TEXTS;
static char *part_names[] = AXIS_NAMES;

int diag_fault;
static unsigned hb_seen;          /* DP_TICKS as last seen */
static int hb_same;               /* ticks it has stood */
static unsigned rom_seg = ROM_SEG, rom_off;   /* the background checksum's place */
static unsigned char rom_acc;
static unsigned pending;          /* warnings found by the tick, to be logged (bit n: code n < 16) */
static unsigned noise_errs, noise_since, noise_quiet = NOISE_QUIET;
static unsigned nmi_seen;
extern unsigned nmi_count;        /* io.s: NMIs (the RAM's parity errors) */
extern unsigned rom_sum(unsigned seg, unsigned off, unsigned n);   /* io.s: n bytes at seg:off, mod 256 */

char *fault_text(code)
int code;
{
    return code > 0 && code <= NFAULT_CODES ? fault_texts[code] : "unknown fault";
}

void diag_stop(fault)
int fault;
{
    outb(PPI_CTRL, PPI_BSR_TRIP);           /* the chain open: the amplifiers' supply off */
    outb(PPI_CTRL, PPI_BSR_BRAKE_ON);
    if (!diag_fault)
        diag_fault = fault;
}

/* The home switches, with the arm homed: each must read as the side of its
 * edge the axis stands on (made on the side ZERO-RETURN found it from:
 * above zero, Z at the top), an axis a tick.  One that does not is stuck
 * (or its cam has slipped): the arm's zeros cannot be trusted.
 * (dp_long is mcom30_home.c's servo_actual again on purpose: that one is in
 * bank 2, and this runs in the tick's interrupt, where a gate's crossing
 * would cost 530 clocks a tick.) */
static long dp_long(off)
int off;
{
    long v = dp_peekw(off) | (long)dp_peekw(off + 2) << 16;
    long w;
    while ((w = dp_peekw(off) | (long)dp_peekw(off + 2) << 16) != v)
        v = w;                           /* (the servo board may be half way through it) */
    return v;
}

static void home_watch()
{
    static int a;
    static char odd[NAXES];              /* looks running that it read the wrong side */
    long d;
    int made, b;
    a = (a + 1) & (NAXES - 1);
    if (!homed || !(dp_peek(DP_SERVO) & (1 << a)))
        return;
    b = DP_AXIS + a * AX_SIZE;
    d = dp_long(b + AX_ACTUAL);          /* (the call first, then the subtraction: bcc */
    d -= home_count[a];                  /*  loses the array's address across the call) */
    if (a == AXIS_Z)
        d = -d;                          /* (Z's switch is made at the top, up counting down) */
    made = dp_peek(b + AX_SWITCH) & SW_HOME;
    if ((d > HOME_MARGIN && !made) || (d < -HOME_MARGIN && made)) {
        if (++odd[a] >= HOME_LOOKS)
            diag_stop(FAULT_HOME_SWITCH << 8 | (a + 1));
    } else
        odd[a] = 0;
}

/* From the 10 ms tick (io.s's interrupt handler), after its EOI and with
 * interrupts on again: the console's and the pendant's characters may come
 * in meanwhile (the next tick cannot: this takes well under a tick). */
void diag_tick()
{
    unsigned t;
    dp_poke(DP_HEART, ticks[0]);            /* ours, for the servo board to watch */
    if (servo_ok && !diag_fault && (inb(PPI_C) & PPI_C_ESTOP)) {
        t = dp_peekw(DP_TICKS);
        if (t != hb_seen) {
            hb_seen = t;
            hb_same = 0;
        } else if (++hb_same >= HB_TICKS)
            diag_stop(FAULT_SERVO_SILENT << 8);
    } else {
        hb_same = -HB_GRACE;
        hb_seen = dp_peekw(DP_TICKS);
    }
    if (!diag_fault)
        home_watch();
    if (nmi_count != nmi_seen) {            /* the RAM's parity (revision B) */
        nmi_seen = nmi_count;
        diag_stop(FAULT_PARITY << 8);
    }
    /* the EPROMs: bank 1 (F000), then bank 2 (D000); each adds to 0 */
    rom_acc += rom_sum(rom_seg, rom_off, ROM_CHUNK);
    rom_off += ROM_CHUNK;
    if (!rom_off) {
        if (rom_acc && !diag_fault)
            diag_stop(FAULT_EPROM << 8 | PART_BANK | (rom_seg == ROM_SEG ? 1 : 2));
        rom_acc = 0;
        rom_seg = rom_seg == ROM_SEG ? ROM2_SEG : ROM_SEG;
    }
    if (!(inb(PPI_C) & PPI_C_BATTERY))
        pending |= 1u << FAULT_BATTERY;
    if (con_errors != noise_errs) {
        if (ticks[0] - noise_since > NOISE_WINDOW) {
            noise_since = ticks[0];
            noise_errs = con_errors;
        } else if (con_errors - noise_errs >= NOISE_ERRORS) {
            if (noise_quiet >= NOISE_QUIET)
                pending |= 1u << FAULT_LINE_NOISE;
            noise_quiet = 0;
            noise_errs = con_errors;
        }
    } else if (noise_quiet < NOISE_QUIET)
        noise_quiet++;
}

/* ZERO-RETURN clears what the main board found, if it has gone: a servo
 * board that ticks again, say.  An EPROM that failed its checksum does
 * not mend: it stands until power-off. */
int diag_clear()
{
    unsigned t0, t;
    int code = diag_fault >> 8;
    if (!diag_fault)
        return 0;
    if (code == FAULT_EPROM) {
        con_puts("? the EPROM failed its checksum: the arm stays stopped until power-off (replace it)\n");
        return -1;
    }
    outb(PPI_CTRL, PPI_BSR_TRIP & ~1);      /* the chain closed again ... */
    t = dp_peekw(DP_TICKS);
    t0 = ticks[0];
    while (ticks[0] - t0 < 5)
        irq_wait();
    if (code == FAULT_SERVO_SILENT && dp_peekw(DP_TICKS) == t) {
        outb(PPI_CTRL, PPI_BSR_TRIP);       /* ... but it still does not tick */
        con_puts("? the servo board still does not tick: the arm stays stopped\n");
        return -1;
    }
    diag_fault = 0;
    return 0;
}

/* "J1: amplifier fault", "EPROM bank 2: EPROM checksum error", ... */
void diag_tell(fault)
int fault;
{
    int part = fault & 15;
    if (fault & PART_BANK) {
        con_puts("EPROM bank ");
        con_putdec(part);
        con_puts(": ");
    } else if (part) {
        con_puts(part_names[(part - 1) & 3]);
        con_puts(": ");
    }
    con_puts(fault_text(fault >> 8));
}

/* ---- the fault log (store.h: ST_LOG) -------------------------------------- */
#define LOGH       ST(ST_LOG)
#define LOGE(i)    ST(ST_LOG + ELOG_HEAD + (i) * ELOG_SIZE)

static int log_ok;                /* the store has the log (layout 4) */

void elog_open()
{
    int i, n = 0, newest = -1;
    unsigned boots;
    log_ok = store[4] == ST_VERSION;
    if (!log_ok)
        return;
    if (!st_whole(LOGH, ELOG_HEAD) || LOGH[ELOG_NEXT] >= ELOG_N || LOGH[ELOG_COUNT] > ELOG_N) {
        /* the header damaged: made again from the entries that are whole */
        for (i = 0; i < ELOG_N; i++)
            if (LOGE(i)[EL_CODE] && st_whole(LOGE(i), ELOG_SIZE)) {
                n++;
                newest = i;
            }
        LOGH[ELOG_COUNT] = n;
        LOGH[ELOG_NEXT] = (newest + 1) % ELOG_N;
        con_puts("Fault log: its header was damaged; made again from the entries\n");
    }
    boots = get16(LOGH + ELOG_BOOTS) + 1;
    put16(LOGH + ELOG_BOOTS, boots);
    st_seal(LOGH, ELOG_HEAD, ELOG_HCHECK);
}

void elog_add(fault)
int fault;
{
    char *e;
    int i, k;
    unsigned long t = *(unsigned long *)ticks;
    if (!log_ok)
        return;
    i = LOGH[ELOG_NEXT];
    e = LOGE(i);
    for (k = 0; k < ELOG_SIZE; k++)
        e[k] = 0;
    for (k = 0; k < 4; k++)
        e[EL_TIME + k] = t >> (8 * k);
    e[EL_CODE] = fault >> 8;
    e[EL_AXIS] = fault;
    if (exec_running) {
        for (k = 0; k < NAME_MAX + 1 && exec_prog[k]; k++)
            e[EL_PROG + k] = exec_prog[k];
        put16(e + EL_LINE, exec_line);
    }
    e[EL_BOOT] = LOGH[ELOG_BOOTS];
    st_seal(e, ELOG_SIZE, EL_CHECK);        /* the entry whole first, then counted */
    LOGH[ELOG_NEXT] = (i + 1) % ELOG_N;
    if (LOGH[ELOG_COUNT] < ELOG_N)
        LOGH[ELOG_COUNT]++;
    st_seal(LOGH, ELOG_HEAD, ELOG_HCHECK);
}

static void put2(v)
unsigned v;
{
    if (v < 10)
        con_putc('0');
    con_putdec(v);
}

/* h:mm:ss.cc from 10 ms ticks */
static void put_time(t)
unsigned long t;
{
    con_putdec((unsigned)(t / 360000L));
    con_putc(':');
    put2((unsigned)(t / 6000 % 60));
    con_putc(':');
    put2((unsigned)(t / 100 % 60));
    con_putc('.');
    put2((unsigned)(t % 100));
}

/* ELOG [CLEAR]: the faults logged, oldest first. */
void mcom_elog(args)
char *args;
{
    int n, i, k, w;
    char *e;
    unsigned long t;
    args = skip_spaces(args);
    if (!log_ok) {
        con_puts("? ELOG: this store has no fault log (laid out by an older ROM; FDEL a program to make room)\n");
        return;
    }
    if (!at_end(args)) {
        if (!(args[0] == 'C' && args[1] == 'L' && args[2] == 'E' && args[3] == 'A' && args[4] == 'R'
              && at_end(args + 5))) {
            con_puts("? ELOG [CLEAR]: unexpected text\n");
            return;
        }
        LOGH[ELOG_COUNT] = 0;               /* counted out first: the entries are then free */
        LOGH[ELOG_NEXT] = 0;
        st_seal(LOGH, ELOG_HEAD, ELOG_HCHECK);
        for (i = 0; i < ELOG_N * ELOG_SIZE; i++)
            LOGE(0)[i] = 0;
        con_puts("Fault log cleared\n");
        return;
    }
    n = LOGH[ELOG_COUNT];
    con_puts("Fault log: ");
    con_count(n, "fault");
    con_puts(" (this is power-on ");
    con_putdec(get16(LOGH + ELOG_BOOTS));
    con_puts(")\n");
    if (!n)
        return;
    con_puts("  #  on   time           program line  fault\n");
    for (k = 0; k < n; k++) {
        i = (LOGH[ELOG_NEXT] + ELOG_N - n + k) % ELOG_N;
        e = LOGE(i);
        con_puts(k + 1 < 10 ? "  " : " ");
        con_putdec(k + 1);
        if (!st_whole(e, ELOG_SIZE) || !e[EL_CODE]) {
            con_puts("  (entry damaged)\n");
            continue;
        }
        con_puts("  ");
        put2(e[EL_BOOT] & 0xFF);
        con_puts("   ");
        t = 0;
        for (w = 3; w >= 0; w--)
            t = t << 8 | (e[EL_TIME + w] & 0xFF);
        put_time(t);
        con_puts("  ");
        for (w = 0; w < NAME_MAX + 1 && e[EL_PROG + w]; w++)
            con_putc(e[EL_PROG + w]);
        for (; w < NAME_MAX + 2; w++)
            con_putc(' ');
        if (e[EL_PROG]) {
            w = get16(e + EL_LINE);
            con_putdec(w);
            con_puts(w < 10 ? "    " : w < 100 ? "   " : w < 1000 ? "  " : " ");
        } else
            con_puts("-    ");
        diag_tell((e[EL_CODE] & 0xFF) << 8 | (e[EL_AXIS] & 0xFF));
        con_puts("\n");
    }
}

/* The warnings the tick found (they do not stop the arm): logged once,
 * and said. */
static unsigned told;             /* the warnings said this power-on (bit n: code n) */

void diag_said(code)
int code;
{
    told |= 1u << code;
}

void diag_poll()
{
    unsigned p;
    int code;
    if (!pending)
        return;
    irq_disable();
    p = pending;
    pending = 0;
    irq_enable();
    for (code = 1; code < 16; code++)
        if (p & (1u << code)) {
            if (code == FAULT_BATTERY && (told & (1u << code)))
                continue;                   /* (a low battery is said once a power-on) */
            told |= 1u << code;
            elog_add(code << 8);
            con_puts("\n! ");
            diag_tell(code << 8);
            con_puts(code == FAULT_BATTERY ? ": replace the battery before the store is lost\n" : "\n");
        }
}
