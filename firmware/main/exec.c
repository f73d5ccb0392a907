/* EXEC -- execution mode (the paper's Table 1).
 *
 * RUN name [, n] [, S] runs a stored program n times, walking its
 * intermediate code (never its source text) one record at a time and
 * handing each to RUN-COM's executor for its token.  With S it shows each
 * line and waits for RETURN before running it.  Ctrl-C or ESC at the
 * console stops the run between lines (and inside DELAY and PAUSE); a
 * runtime error stops it, naming the line. */
#include "board.h"
#include "io.h"
#include "conio.h"
#include "lang.h"
#include "exec.h"
#include "diag.h"

#define CR  0x0D
#define ETX 0x03              /* Ctrl-C */
#define ESC 0x1B

int exec_line;
int exec_running;
char exec_prog[NAME_MAX + 1];
int exec_target;
char *exec_error;
char exec_errbuf[80];
unsigned char *exec_rec;
int exec_lines;

static char *img;             /* the program's image, in the store */
static unsigned var_base = VAR_BASE;
static unsigned line_off[MAX_LINES + 2];
static int lab_line[NLABELS];

static unsigned char *line_record(n)
int n;
{
    char *p = img + line_off[n];
    return (unsigned char *)p + 1 + (unsigned char)p[0];
}

/* The line of each label, and where each line starts. */
static void index_program()
{
    int n, i;
    unsigned off = IMG_LINES;
    unsigned char *r;
    exec_lines = get16(img);
    for (i = 0; i < NLABELS; i++)
        lab_line[i] = 0;
    for (n = 1; n <= exec_lines; n++) {
        line_off[n] = off;
        r = line_record(n);
        if (r[2] != NO_LABEL && r[2] < NLABELS)
            lab_line[r[2]] = n;
        off += 1 + (unsigned char)img[off] + r[0];
    }
}

char *exec_image()
{
    return img;
}

/* The paper's rules for FOR, as the program starts.  Its <var1>'s old
 * value is cleared to NULL (the paper clears it as the line is registered;
 * here the registration takes effect when the program runs, so an edit
 * quit with Q or a program deleted leaves every value as it was).  Then,
 * told statically in the program's text order: a variable FOR reads must
 * have a value in the store, or be given one by an earlier line (SETI, or
 * a FOR's own variable).  0, or the line that breaks it (exec_error says
 * which variable). */
static int check_fors()
{
    static char known[NVARS];
    unsigned char *r;
    unsigned v;
    int n, k, i;
    for (n = 1; n <= exec_lines; n++) {
        r = line_record(n);
        if (r[1] == TK_FOR && r[3] < NVARS) {
            put16(VAR(r[3]) + VAR_VALUE, 0);
            VAR(r[3])[VAR_SET] = 0;
            VAR_SEAL(r[3]);
        }
    }
    for (i = 0; i < NVARS; i++)
        known[i] = VAR(i)[VAR_SET] != 0;
    for (n = 1; n <= exec_lines; n++) {
        r = line_record(n);
        if (r[1] == TK_FOR) {
            for (k = 4; k <= (r[0] == 11 ? 8 : 6); k += 2) {
                v = (unsigned)r[k] << 8 | r[k + 1];
                if (v >= var_base && v - var_base < NVARS && !known[v - var_base]) {
                    exec_line = n;
                    x_fail_name("FOR: no value before the program runs: ", VAR(v - var_base));
                    return n;
                }
            }
        }
        if ((r[1] == TK_FOR || r[1] == TK_SETI) && r[3] < NVARS)
            known[r[3]] = 1;
    }
    return 0;
}

int x_label_line(idx)
int idx;
{
    return idx < NLABELS ? lab_line[idx] : 0;
}

int x_fail(msg)
char *msg;
{
    exec_error = msg;
    return X_ERROR;
}

int x_fail_name(msg, name)
char *msg;
char *name;
{
    str_cat(exec_errbuf, str_cat(exec_errbuf, 0, msg, 50), name, 62);
    return x_fail(exec_errbuf);
}

/* A val operand: an integer, or a variable that must have a value. */
int x_val(p, out)
unsigned char *p;
unsigned *out;
{
    unsigned v = (unsigned)p[0] << 8 | p[1];
    char *var;
    int i;
    if (v >= VAR_BASE) {
        i = v - var_base;               /* (bcc mis-folds v - 65486u as a constant) */
        var = VAR(i);
        if (!var[VAR_SET]) {
            x_fail_name("no value yet in variable ", var);
            return -1;
        }
        v = get16(var + VAR_VALUE);
    }
    *out = v;
    return 0;
}

/* Ctrl-C or ESC typed?  (Anything else typed meanwhile stays for the prompt.) */
int x_abort_key()
{
    return con_abort();
}

int x_wait_ticks(t)
unsigned t;
{
    unsigned start = ticks[0];
    while ((unsigned)(ticks[0] - start) < t) {
        if (x_abort_key())
            return X_ABORT;
        irq_wait();
    }
    return X_NEXT;
}

int x_wait_return()
{
    int c;
    for (;;) {
        c = con_getc();
        if (c == CR)
            return X_NEXT;
        if (c == ETX || c == ESC)
            return X_ABORT;
    }
}

static int run_once(step)
int step;
{
    int r;
    exec_line = 1;
    runcom_start();
    while (exec_line >= 1 && exec_line <= exec_lines) {
        if (x_abort_key())
            return X_ABORT;
        diag_poll();                  /* a warning the monitors found (the battery ...) */
        if (servo_fault_new())        /* the arm stopped under us (a DELAY, a PAUSE ...) */
            return X_ERROR;
        if (step) {
            list_line(img, exec_line);
            if (x_wait_return() == X_ABORT)
                return X_ABORT;
        }
        exec_rec = line_record(exec_line);
        r = run_record(exec_rec);
        if (r == X_NEXT)
            exec_line++;
        else if (r == X_JUMP)
            exec_line = exec_target;
        else
            return r;
    }
    return X_NEXT;
}

static void run_program(char *args);

/* RUN name [, n] [, S]: where it is, known while it runs (the fault log's) */
void mcom_run(args)
char *args;
{
    exec_running = 0;
    run_program(args);
    exec_running = 0;
}

static void run_program(args)
char *args;
{
    char name[NAME_MAX + 1];
    char *p = args;
    long times = 1;
    int step = 0, i, n = 0, r;
    unsigned k;                   /* the run being made: up to 65485, past an int's range */
    p = skip_spaces(p);
    while (is_letter(*p) && n < NAME_MAX)
        name[n++] = *p++;
    name[n] = 0;
    if (!n || is_letter(*p) || is_digit(*p)) {
        con_puts("? RUN name [, n] [, S]: expected a program name (letters, at most 5)\n");
        return;
    }
    p = skip_spaces(p);
    if (*p == ',') {
        p = skip_spaces(p + 1);
        if (*p == 'S' && at_end(p + 1)) {
            step = 1;
            p++;
        } else if (parse_fixed(&p, &times, 0) || times < 1 || times > 65485L) {
            con_puts("? RUN name, n: n is 1..65485\n");
            return;
        }
        p = skip_spaces(p);
        if (*p == ',') {
            p = skip_spaces(p + 1);
            if (*p != 'S' || !at_end(p + 1)) {
                con_puts("? RUN name, n, S: expected S (single step)\n");
                return;
            }
            step = 1;
            p++;
        }
    }
    if (!at_end(p)) {
        con_puts("? RUN name [, n] [, S]: unexpected text\n");
        return;
    }
    i = prog_find(name);
    if (i < 0) {
        con_puts("? RUN: no program ");
        con_puts(name);
        con_puts("\n");
        return;
    }
    if (prog_damaged(i, "RUN"))
        return;
    img = ST(get16(DIRENT(i) + DIR_OFFSET));
    if (get16(img) > MAX_LINES) {
        con_puts("? RUN: the program is longer than execution mode handles (300 lines)\n");
        return;
    }
    index_program();
    for (n = 0; n <= NAME_MAX; n++)
        exec_prog[n] = name[n];
    exec_running = 1;
    con_puts("RUN ");
    con_puts(name);
    con_puts(step ? ": one line a RETURN, ESC stops\n" : ": running, ESC stops\n");
    for (k = 1; (long)k <= times; k++) {
        r = k == 1 && check_fors() ? X_ERROR : run_once(step);
        if (r == X_ERROR) {
            con_puts("? line ");
            con_putdec(exec_line);
            con_puts(": ");
            con_puts(exec_error);
            con_puts("\n");
            list_line(img, exec_line);
            return;
        }
        if (r == X_ABORT) {
            con_puts("RUN ");
            con_puts(name);
            con_puts(" aborted at line ");
            con_putdec(exec_line);
            con_puts("\n");
            return;
        }
        if (r == X_STOP)
            break;
    }
    if ((long)k > times)
        k = (unsigned)times;
    con_puts("RUN ");
    con_puts(name);
    con_puts(": done, ");
    con_count(k, "time");
    con_puts("\n");
}
