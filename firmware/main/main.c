/* MAIN -- monitor mode (the paper's Table 1): the main flow of the whole
 * system.  It brings up the board's chips, greets the operator, and reads
 * monitor commands from the console.  The commands themselves (MCOM-10,
 * MCOM-20, MCOM-30) and the editor arrive with the language. */
#include "board.h"
#include "io.h"
#include "conio.h"
#include "servo.h"

#define LINE_MAX 72

static char line[LINE_MAX + 1];

/* 8251A: the data sheet's safe reset -- three dummy control writes, then
 * internal reset -- then mode (async, x1 clock, 8 data bits, no parity,
 * 1 stop bit) and command (TxEN, DTR, RxE, error reset, RTS). */
static void usart_init(ctrl)
int ctrl;
{
    outb(ctrl, 0);
    outb(ctrl, 0);
    outb(ctrl, 0);
    outb(ctrl, 0x40);
    outb(ctrl, 0x4D);
    outb(ctrl, 0x37);
}

static void pit_load(counter, control, count)
int counter;
int control;
unsigned count;
{
    outb(PIT_CTRL, control);
    outb(counter, count & 0xFF);
    outb(counter, count >> 8);
}

static void init_chips()
{
    /* 8253: ch0 mode 2 (rate generator) for the 10 ms tick; ch1 and ch2
     * mode 3 (square wave) as the USARTs' baud clocks. */
    pit_load(PIT_CH0, 0x34, PIT_TICK_COUNT);
    pit_load(PIT_CH1, 0x76, CON_BAUD_DIV);
    pit_load(PIT_CH2, 0xB6, PND_BAUD_DIV);

    usart_init(CON_STAT);
    usart_init(PND_STAT);

    /* 8255, mode 0: A in (external inputs), B out (external outputs),
     * C upper in (E-stop), C lower out (gripper, brake); outputs off. */
    outb(PPI_CTRL, 0x98);
    outb(PPI_B, 0);
    outb(PPI_C, 0);

    /* 8259A: ICW1 edge triggered, single, ICW4 follows; ICW2 vector base;
     * ICW4 8086 mode, normal EOI; OCW1 unmasks the tick, the console and
     * the servo board. */
    outb(PIC_CMD, 0x13);
    outb(PIC_DATA, PIC_VECTOR_BASE);
    outb(PIC_DATA, 0x01);
    outb(PIC_DATA, ~((1 << IRQ_PIT) | (1 << IRQ_CONSOLE) | (1 << IRQ_SERVO)) & 0xFF);
}

static void banner()
{
    con_puts("\nSCARA86 robot controller -- main CPU 8086 at 5 MHz\n");
    con_puts("Robot language after Lee, Ko, Ha and Lee (SNU)   ROM 0.1\n");
    con_puts("RAM 64K  CMOS 32K  DUAL-PORT 2K\n");
}

static int is_space(c)
int c;
{
    return c == ' ' || c == '\t';
}

/* Split off the command word, upper-cased in place; returns the rest. */
static char *command_word(s)
char *s;
{
    while (*s && !is_space(*s)) {
        if (*s >= 'a' && *s <= 'z')
            *s -= 'a' - 'A';
        s++;
    }
    if (*s)
        *s++ = 0;
    while (is_space(*s))
        s++;
    return s;
}

static void monitor_command(s)
char *s;
{
    char *word;
    while (is_space(*s))
        s++;
    if (!*s)
        return;
    word = s;
    command_word(s);
    con_puts("? unknown command: ");
    con_puts(word);
    con_puts("\n");
}

void main()
{
    init_chips();
    irq_enable();
    banner();
    servo_report();
    for (;;) {
        con_puts("> ");
        con_getline(line, LINE_MAX);
        monitor_command(line);
    }
}
