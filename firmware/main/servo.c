/* servo.c -- the link to the servo board through the dual-port RAM.
 *
 * A command goes into DP_CMD (arguments from DP_ARGS), the doorbell rings
 * RST 6.5 on the 8085, and the answer comes back in DP_REPLY (the command
 * with REPLY_DONE set, then its data) together with an IRQ3.  The layout
 * is board.py's DPRAM_LAYOUT, through board.h. */
#include "board.h"
#include "io.h"
#include "conio.h"
#include "servo.h"

#define PING_TIMEOUT 10          /* ticks: 100 ms */

static unsigned ping_tick;       /* the servo board's tick count in its answer */
int servo_ok;                    /* the servo board answered at power-on */

/* PING: returns the 10 ms ticks the answer took, or -1 without one. */
int servo_ping(token)
int token;
{
    unsigned t0;
    unsigned irqs;
    dp_poke(DP_REPLY, 0);
    dp_poke(DP_ARGS, token);
    dp_poke(DP_CMD, CMD_PING);
    irqs = servo_irqs;
    t0 = ticks[0];
    servo_ring();
    for (;;) {
        irq_disable();
        if (servo_irqs != irqs && dp_peek(DP_REPLY) == (CMD_PING | REPLY_DONE))
            break;
        if (ticks[0] - t0 > PING_TIMEOUT) {
            irq_enable();
            return -1;
        }
        irq_wait();                  /* STI; HLT: the next tick or the answer */
    }
    irq_enable();
    if (dp_peek(DP_REPLY_DATA) != token)
        return -1;
    ping_tick = dp_peek(DP_REPLY_DATA + 1) | dp_peek(DP_REPLY_DATA + 2) << 8;
    servo_ok = 1;
    return ticks[0] - t0;
}

void servo_report()
{
    int t = servo_ping(0x5A);
    if (t < 0) {
        con_puts("Servo board: no answer to PING (motion unavailable)\n");
        return;
    }
    con_puts("Servo board: 8085 answered PING at its tick ");
    con_putdec(ping_tick);
    con_puts(", IRQ3 seen\n");
}

/* ---- the setpoint ring ---------------------------------------------------
 * Motion reaches the servo board as segments: per axis a step (counts
 * and 1/256 counts added to its setpoint on every 2 ms servo tick), a
 * feed-forward for the servo output, and a length in ticks, normally 5
 * (10 ms).  The planner (MCOM-30) queues them here, waiting when the
 * queue is full; the 10 ms timer interrupt hands them on to the ring in
 * dual-port RAM (docs/dpram.md), keeping it RING_AHEAD segments ahead of
 * the 8085 so that the servo board never waits for one. */
#define MQ_N 4                   /* the queue: 40 ms of motion (the latency of an abort) */
#define RING_AHEAD 2

static char mq[MQ_N][RING_ENTRY];     /* each laid out as a ring entry (RING_LAYOUT) */
static int mq_head;              /* written by the planner */
static int mq_tail;              /* written by the tick */

/* From the 10 ms timer interrupt (io.s): at most two segments a tick, so
 * that the ring fills up after a start and then stays RING_AHEAD ahead. */
void servo_tick()
{
    int head, tail, fill, k;
    for (k = 0; k < 2 && mq_tail != mq_head; k++) {
        head = dp_peek(DP_RHEAD);
        tail = dp_peek(DP_RTAIL);
        fill = (head - tail) & (RING_N - 1);
        if (fill >= RING_AHEAD)
            return;
        dp_copy(DP_RING + RING_ENTRY * head, mq[mq_tail], RE_TICKS + 1);
        dp_poke(DP_RHEAD, (head + 1) & (RING_N - 1));
        mq_tail = (mq_tail + 1) % MQ_N;
    }
}

/* Queue a segment: each axis' step in 1/256 counts per servo tick, its
 * feed-forward (DAC steps), the length in ticks.  Waits while the queue
 * is full; if the servo board takes nothing for 0.5 s (halted by the
 * E-stop, say), the queue is dropped and seg_stalled set, for the planner
 * to report. */
#define STALL_TICKS 50
int seg_stalled;

/* Waited `limit` ticks since t0?  Then the servo board has stalled: the
 * queue is dropped and seg_stalled set. */
static int stalled_since(t0, limit)
unsigned t0;
unsigned limit;
{
    if (ticks[0] - t0 <= limit)
        return 0;
    seg_stalled = 1;
    seg_flush();
    return 1;
}

void seg_push(step256, ff, len)
long *step256;
int *ff;
int len;
{
    int a, next = (mq_head + 1) % MQ_N;
    char *e = mq[mq_head];
    unsigned t0 = ticks[0];
    while (next == mq_tail) {
        if (stalled_since(t0, STALL_TICKS))
            return;
        irq_wait();
    }
    for (a = 0; a < 4; a++) {
        /* The step's bytes, little-endian: the fraction, then the whole
         * counts (floor, so that the fraction is positive); |step| < 2^23. */
        char *b = (char *)&step256[a];
        e[RE_FRAC + a] = b[0];
        *(int *)(e + RE_STEP + 2 * a) = *(int *)(b + 1);
        *(int *)(e + RE_FF + 2 * a) = ff[a];
    }
    e[RE_TICKS] = len;
    mq_head = next;
}

/* Drop what is queued and not yet handed on (the ring's segments still run). */
void seg_flush()
{
    irq_disable();
    mq_head = mq_tail;
    irq_enable();
}

/* Nothing queued, nothing in the ring, the last segment done: the
 * setpoints stand. */
int seg_idle()
{
    return mq_head == mq_tail && dp_peek(DP_RHEAD) == dp_peek(DP_RTAIL) && !dp_peek(DP_RBUSY);
}

/* Until the setpoints stand: 0, or -1 (seg_stalled) if the servo board
 * has not got there in the queue's and the ring's time and 0.5 s more. */
int seg_wait()
{
    unsigned t0 = ticks[0];
    while (!seg_idle()) {
        if (stalled_since(t0, STALL_TICKS + MQ_N + RING_N))
            return -1;
        irq_wait();
    }
    return 0;
}
