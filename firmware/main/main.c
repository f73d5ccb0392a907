/* MAIN -- monitor mode (the paper's Table 1): the main flow of the whole
 * system.  It brings up the board's chips, greets the operator, and reads
 * monitor commands from the console.  The commands themselves (MCOM-10,
 * MCOM-20, MCOM-30) and the editor arrive with the language. */
#include "board.h"
#include "io.h"
#include "conio.h"
#include "servo.h"
#include "lang.h"
#include "exec.h"
#include "diag.h"

char line[LINE_MAX + 1];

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
     * ICW4 8086 mode, normal EOI; OCW1 unmasks the tick, the console, the
     * pendant, the servo board and the E-stop. */
    outb(PIC_CMD, 0x13);
    outb(PIC_DATA, PIC_VECTOR_BASE);
    outb(PIC_DATA, 0x01);
    outb(PIC_DATA, ~((1 << IRQ_TICK) | (1 << IRQ_CONSOLE) | (1 << IRQ_PENDANT) | (1 << IRQ_SERVO) | (1 << IRQ_ESTOP)) & 0xFF);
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

char *skip_spaces(s)
char *s;
{
    while (is_space(*s))
        s++;
    return s;
}

int at_end(s)
char *s;
{
    return !*skip_spaces(s);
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

static void upcase(s)
char *s;
{
    for (; *s; s++)
        if (*s >= 'a' && *s <= 'z')
            *s -= 'a' - 'A';
}

static void mon_edit(args)
char *args;
{
    char name[NAME_MAX + 1];
    int n = 0;
    char *p = args;
    if (!is_letter(*p)) {
        con_puts("? EDIT name: expected a program name (letters only)\n");
        return;
    }
    while (is_letter(*p) || is_digit(*p)) {
        if (is_digit(*p) || n == NAME_MAX) {
            con_puts(is_digit(*p) ? "? EDIT: a name is letters only: no digits\n"
                                  : "? EDIT: a name has at most 5 letters\n");
            return;
        }
        name[n++] = *p++;
    }
    name[n] = 0;
    if (!at_end(p)) {
        con_puts("? EDIT name: one name only\n");
        return;
    }
    editor(name);
}

static void mon_llimit(args)
char *args;
{
    mcom_limit(args, 0);
}

static void mon_ulimit(args)
char *args;
{
    mcom_limit(args, 1);
}

/* The 14 monitor commands of the paper, and HELP (or ?) that lists them. */
struct moncmd {
    char *name;
    void (*run)();
    char *usage;
};

static void mon_help(char *args);

static struct moncmd moncmds[] = {
    {"EDIT", mon_edit, "EDIT name          the editor: a new or a stored program"},
    {"INITIAL", mcom_initial, "INITIAL            erase programs, locations, variables (asks Y/N)"},
    {"SPEED", mcom_speed, "SPEED [n]          the monitor's speed, 1..100 %"},
    {"RUN", mcom_run, "RUN name [, n] [, S]  run a program n times, S: line by line"},
    {"HERE", mcom_here, "HERE loc           the arm's pose into a location"},
    {"TEACH", mcom_teach, "TEACH [prog]       jog from the pendant, RECORD poses (into prog)"},
    {"LDIR", mcom_ldir, "LDIR               the locations"},
    {"LSET", mcom_lset, "LSET loc = x, y, z, r   set a location (mm, degrees)"},
    {"LLIMIT", mon_llimit, "LLIMIT [axis, value]    a lower soft limit, or the table"},
    {"ULIMIT", mon_ulimit, "ULIMIT [axis, value]    an upper soft limit, or the table"},
    {"LDELETE", mcom_ldelete, "LDELETE loc        unset a location"},
    {"ZERO-RETURN", mcom_zero_return, "ZERO-RETURN        home every axis"},
    {"FDIR", mcom_fdir, "FDIR               the programs"},
    {"FDEL", mcom_fdel, "FDEL name          delete a program"},
    {"DIAG", mcom_diag, "DIAG               the self-test (homed: each axis driven a little)"},
    {"ELOG", mcom_elog, "ELOG [CLEAR]       the fault log (or empty it)"},
    {"HELP", mon_help, "HELP (or ?)        this list"},
    {"?", mon_help, 0},
    {0, 0, 0}
};

static void mon_help(args)
char *args;
{
    int i;
    for (i = 0; moncmds[i].name; i++)
        if (moncmds[i].usage) {
            con_puts("  ");
            con_puts(moncmds[i].usage);
            con_puts("\n");
        }
    con_puts("In the editor: L [n[,m]] list, D n[,m] delete, I n insert before, T loc / TS loc\n"
             "teach, E save, Q quit; any other line is a program line (docs/language.md)\n");
}


static void monitor_command(s)
char *s;
{
    char *word, *args;
    int i;
    s = skip_spaces(s);
    if (!*s)
        return;
    word = s;
    args = command_word(s);
    upcase(args);
    for (i = 0; moncmds[i].name; i++)
        if (str_eq(moncmds[i].name, word)) {
            (*moncmds[i].run)(args);
            return;
        }
    con_puts("? unknown command: ");
    con_puts(word);
    con_puts("\n");
}

/* While the console waits for a line: a fault is told at once (and a
 * warning the monitors found). */
extern void (*con_idle)();
static void fault_watch()
{
    extern char *exec_error;
    diag_poll();
    if (servo_fault_new()) {
        con_puts("\n! ");
        con_puts(exec_error);
        con_puts("\n");
    }
}

void main()
{
    init_chips();
    irq_enable();
    banner();
    store_open();
    elog_open();
    servo_report();
    servo_init();
    post_run();
    con_idle = fault_watch;
    for (;;) {
        con_puts("> ");
        con_getline(line, LINE_MAX);
        monitor_command(line);
    }
}
