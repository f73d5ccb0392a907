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
