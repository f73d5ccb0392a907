/* DIAG, part 2 (docs/faults.md): the self-test, at power-on and on demand.
 *
 * At power-on (post_run), before anything moves: both EPROMs' checksums,
 * the static RAM below the data segment, the CMOS battery, the chips' own
 * read-backs (the 8259A's mask, the 8253's counter running, both 8251As'
 * status, the 8255's output latches), the servo board's answer (the PING
 * of power-on) and its own self-test (its EPROM, its RAM), and each axis'
 * amplifier ready.  The arm
 * is never moved by it.  DIAG at the monitor runs the same again, and with
 * the arm homed (the operator has asked it to move) also drives each axis
 * a little and back: its brake released, its encoder counting.  A finding
 * is said on its line and logged; an EPROM that fails keeps the arm
 * stopped until power-off. */
#include "board.h"
#include "io.h"
#include "conio.h"
#include "lang.h"
#include "servo.h"
#include "exec.h"
#include "mcom30.h"
#include "main.h"
#include "diag.h"
#include "mcom20.h"
#include "mlib.h"

#define TEST_TIMEOUT 50              /* ticks (500 ms) for the servo board's self-test */
#define NUDGE_STEP   16              /* counts a servo tick an axis is driven by DIAG ... */
#define NUDGE_TICKS  10              /* ... for this many 10 ms segments: 800 counts */

int post_ms;
static int findings;
static int quiet;                    /* at power-on: an item is said only when it fails */
static char *pending_item;           /* (the item a finding belongs to, not said yet) */
static char *item;                   /* the item under test */
static char *first_bad;              /* the first item with a finding (the pendant shows it) */
static int eprom_bad;                /* an EPROM that failed: the arm stopped once the test is over */
extern unsigned rom_sum(unsigned seg, unsigned off, unsigned n);
extern unsigned ram_test(unsigned seg, unsigned off, unsigned words);   /* io.s: 0, or the failing word's offset + 1 */

static void post_pending()
{
    if (pending_item) {
        con_puts("  ");
        con_puts(pending_item);
        con_puts(": ");
        pending_item = 0;
    }
}

static void post_item(what)
char *what;
{
    pending_item = item = what;
    if (!quiet)
        post_pending();
}

/* What an item says past its name (at power-on: only for a finding). */
static void post_say(text)
char *text;
{
    post_pending();
    con_puts(text);
}

static void post_ok()
{
    if (!quiet)
        con_puts("ok\n");
    pending_item = 0;
}

/* A finding counted, and the first one's item kept. */
static void found()
{
    if (!findings++)
        first_bad = item;
}

/* A finding: said after its item, logged, counted. */
static void post_bad(fault, why)
int fault;
char *why;
{
    post_say(why);
    con_puts("\n");
    if (fault)
        elog_add(fault);
    found();
}

static void eprom(bank, seg)
int bank;
unsigned seg;
{
    unsigned s = rom_sum(seg, 0, 0x8000) + rom_sum(seg, 0x8000, 0x8000);
    post_item(bank == 1 ? "EPROM bank 1 (F0000h)" : "EPROM bank 2 (D0000h)");
    if (!(s & 0xFF)) {
        post_ok();
        return;
    }
    post_say("checksum ");
    con_puthex(s & 0xFF, 2);
    con_puts("h, not 00h: ");
    post_bad(0, "FAILED (the arm stays stopped)");  /* (logged as the stop is told) */
    eprom_bad = FAULT_EPROM << 8 | PART_BANK | bank;   /* (the stop after the rest is tested) */
}

static void ram()
{
    unsigned at = ram_test(RAM_SEG, 0x400, (0x8000 - 0x400) / 2);
    post_item("RAM 00400h-07FFFh");
    if (!at) {
        post_ok();
        return;
    }
    post_say("word at ");
    con_puthex(at - 1, 4);
    con_puts("h does not hold its pattern: ");
    post_bad(FAULT_SELFTEST << 8, "FAILED");
}

static unsigned pit0()
{
    unsigned lo;
    outb(PIT_CTRL, 0x00);                /* counter 0 latched; then its low byte, its high */
    lo = inb(PIT_CH0);
    return lo | inb(PIT_CH0) << 8;
}

static void chips()
{
    unsigned a, b;
    int k;
    post_item("8259A");
    if (inb(PIC_DATA) == (~((1 << IRQ_TICK) | (1 << IRQ_CONSOLE) | (1 << IRQ_PENDANT) | (1 << IRQ_SERVO)
                            | (1 << IRQ_ESTOP)) & 0xFF))
        post_ok();
    else
        post_bad(FAULT_SELFTEST << 8, "its mask does not read back");
    post_item("8253");
    a = pit0();
    for (k = 0; k < 50; k++)
        b = pit0();
    if (a != b && a <= PIT_TICK_COUNT && b <= PIT_TICK_COUNT)
        post_ok();
    else
        post_bad(FAULT_SELFTEST << 8, "counter 0 does not count");
    post_item("8251A console, pendant");
    a = inb(CON_STAT);
    b = inb(PND_STAT);
    if ((a & 0x80) && (b & 0x80) && a != 0xFF && b != 0xFF)
        post_ok();
    else
        post_bad(FAULT_SELFTEST << 8, "a status does not read as set up");
}

/* The servo board: PING, then its own self-test. */
static void servo_board()
{
    unsigned t0, irqs;
    int r;
    post_item("servo board");
    if (!servo_ok) {                     /* (the PING at power-on, servo_report) */
        post_bad(FAULT_SERVO_SILENT << 8, "no answer to PING (motion unavailable)");
        return;
    }
    dp_poke(DP_REPLY, 0);
    dp_poke(DP_CMD, CMD_TEST);
    irqs = servo_irqs;
    t0 = ticks[0];
    servo_ring();
    /* (polled, not halted: a host without the symbol map takes a halted,
     * quiet 8086 for one that waits at its prompt.  The IRQ3 count first:
     * the answer, past the doorbell's short quanta, is taken at the 1 ms
     * quantum's end, docs/dpram.md) */
    while (!(servo_irqs != irqs && dp_peek(DP_REPLY) == (CMD_TEST | REPLY_DONE)))
        if (ticks[0] - t0 > TEST_TIMEOUT) {
            post_bad(FAULT_SERVO_SILENT << 8, "no answer to its self-test");
            return;
        }
    r = dp_peek(DP_REPLY_DATA);
    if (r == 0xFF) {
        post_say("busy (an axis under control): not tested\n");
        return;
    }
    if (!r) {
        if (!quiet)
            con_puts("ok (its EPROM, its RAM)\n");
        pending_item = 0;
        return;
    }
    post_say("");
    if (r & 1) {
        con_puts("its EPROM's checksum is ");
        con_puthex(dp_peek(DP_REPLY_DATA + 1), 2);
        con_puts("h, not 00h");
        if (r & 2)
            con_puts("; ");
    }
    if (r & 2)
        con_puts("its RAM does not hold its pattern");
    con_puts(": ");
    post_bad(FAULT_SELFTEST << 8, "FAILED");
}

static void amplifiers()
{
    int a, sw, n = 0;
    post_item("amplifiers");
    for (a = 0; a < NAXES; a++) {
        sw = dp_peek(axis_block(a) + AX_SWITCH);
        if (sw & SW_AMP_FAULT) {
            post_say(n++ ? ", " : "");
            con_puts(axis_names[a]);
            elog_add(FAULT_AMP << 8 | (a + 1));
            found();
        }
    }
    if (n)
        con_puts(" not ready (its fault line)\n");
    else if (!quiet)
        con_puts("ready\n");
    pending_item = 0;
}

/* The tests that move nothing. */
static void standing(at_power_on)
int at_power_on;
{
    eprom(1, ROM_SEG);
    eprom(2, ROM2_SEG);
    if (at_power_on)
        ram();                           /* (destructive: only before anything lives there) */
    if (at_power_on) {
        post_item("CMOS store");
        if (store_lost)                  /* (store_open asked whether to format it) */
            post_bad(FAULT_STORE_LOST << 8, "LOST at power-off: what it held is gone");
        else
            post_ok();
    }
    post_item("CMOS battery");
    if (inb(PPI_C) & PPI_C_BATTERY)
        post_ok();
    else {
        post_bad(FAULT_BATTERY << 8, "LOW: replace it before the store is lost");
        diag_said(FAULT_BATTERY);
    }
    chips();
    if (at_power_on) {
        post_item("8255");
        if (inb(PPI_B) == 0 && (inb(PPI_C) & 0x0F) == 0)
            post_ok();
        else
            post_bad(FAULT_SELFTEST << 8, "an output latch does not read back");
    }
    servo_board();
    if (servo_ok)
        amplifiers();
}

static void summary(t0)
unsigned t0;
{
    post_ms = (ticks[0] - t0) * 10;
    con_puts(findings ? "Self-test: " : quiet ? "Self-test: passed (EPROMs, RAM, CMOS store and battery, chips, "
                                                "servo board, amplifiers), " : "Self-test: passed, ");
    if (findings) {
        con_count(findings, "finding");
        con_puts(", ");
    }
    con_putdec(post_ms);
    con_puts(" ms\n");
}

/* The pendant's display, a row (docs/pendant.md's frame: STX, the row's
 * digit, PND_COLS characters, ETX), each byte as the 8251A takes it --
 * and none at all once it has not for a tick (no pendant's line there). */
static int pnd_put(c)
int c;
{
    unsigned t0 = ticks[0];
    while (!(inb(PND_STAT) & 1))
        if (ticks[0] - t0 > 1)
            return -1;
    outb(PND_DATA, c);
    return 0;
}

static int pnd_row(r, text)
int r;
char *text;
{
    int k = 0;
    if (pnd_put(PND_STX) || pnd_put('1' + r))
        return -1;
    for (; k < PND_COLS; k++)
        if (pnd_put(*text && *text != '(' ? *text++ : ' '))   /* ("EPROM bank 1 (F0000h)": the name) */
            return -1;
    return pnd_put(PND_ETX);
}

/* The verdict on the pendant too: the operator may stand at the arm. */
static void post_pendant()
{
    char row[PND_COLS + 1];
    int n;
    if (findings) {
        if (!pnd_row(0, "SELF-TEST FAILED"))
            pnd_row(1, first_bad);       /* (the first; the console lists them all) */
        return;
    }
    n = fixed_text(row, (long)post_ms, 0);
    str_cat(row, n, " ms", PND_COLS);
    if (!pnd_row(0, "SELF-TEST PASSED"))
        pnd_row(1, row);
}

void post_run()
{
    unsigned t0 = ticks[0];
    findings = 0;
    quiet = 1;                           /* (DIAG says every item) */
    eprom_bad = 0;
    standing(1);
    summary(t0);
    post_pendant();
    quiet = 0;
    if (eprom_bad)
        diag_stop(eprom_bad);
}

/* Each axis driven NUDGE_TICKS segments one way and as many back: its
 * encoder must count, and come back within a few counts. */
static void nudge()
{
    long steps[NAXES];
    static int no_ff[NAXES];
    int a, k, moved;
    unsigned c0;
    for (a = 0; a < NAXES; a++) {
        post_item(axis_names[a]);
        c0 = dp_peekw(axis_block(a) + AX_ACTUAL);
        steps[0] = steps[1] = steps[2] = steps[3] = 0;
        steps[a] = 256L * (a == AXIS_Z ? NUDGE_STEP : -NUDGE_STEP);   /* (Z: down, off its home) */
        for (k = 0; k < NUDGE_TICKS; k++)
            seg_push(steps, no_ff, 5);
        seg_wait();
        moved = dp_peekw(axis_block(a) + AX_ACTUAL) - c0;
        steps[a] = -steps[a];
        for (k = 0; k < NUDGE_TICKS; k++)
            seg_push(steps, no_ff, 5);
        seg_wait();
        if (servo_fault()) {
            con_puts(exec_error);
            con_puts("\n");
            found();
            return;
        }
        if (moved < 0)
            moved = -moved;
        if (moved < NUDGE_STEP * 5 * NUDGE_TICKS / 2)
            post_bad(FAULT_NO_COUNTS << 8 | (a + 1), a == AXIS_Z ? "did not move: its brake, or its encoder"
                                                             : "did not move: its encoder");
        else {
            con_puts("moves, counts ");
            con_putdec(moved);
            con_puts("\n");
        }
    }
}

/* DIAG: the self-test on demand. */
void mcom_diag(args)
char *args;
{
    unsigned t0 = ticks[0];
    if (!at_end(args)) {
        con_puts("? DIAG takes no arguments\n");
        return;
    }
    findings = 0;
    quiet = 0;
    con_puts("DIAG:\n");
    eprom_bad = 0;
    standing(0);
    if (eprom_bad)
        diag_stop(eprom_bad);
    if (homed && !diag_fault) {
        con_puts("  the axes (homed: each driven a little and back)\n");
        nudge();
    } else
        con_puts("  the axes: not driven (ZERO-RETURN first)\n");
    summary(t0);
}
