/* io.h -- the 8086 assembly I/O routines of io.s, as seen from C. */
#ifndef IO_H
#define IO_H

int inb(int port);
void outb(int port, int value);
void irq_enable(void);
void irq_disable(void);
void irq_wait(void);

void con_putc(int c);
int con_getc(void);
int con_poll(void);
int con_abort(void);               /* Ctrl-C or ESC waiting: taken, 1; else 0, the rest left */
int pnd_poll(void);                /* a byte from the teach pendant, or -1 */

int dp_peek(int offset);
void dp_poke(int offset, int value);
unsigned dp_peekw(int offset);
void dp_pokew(int offset, unsigned value);
void dp_copy(int offset, char *src, int n);
void servo_ring(void);

extern unsigned ticks[2];        /* 10 ms ticks since reset, low word first */
extern unsigned con_errors;      /* console characters lost (overrun, framing, full ring) */
extern unsigned pnd_errors;      /* pendant bytes lost */
extern unsigned irq_stray;       /* interrupts on IRQ5-7 (not served) */
extern unsigned servo_irqs;      /* IRQ3s from the servo board */
extern unsigned estop_irqs;      /* IRQ4s: the E-stop chain opened */

#endif
