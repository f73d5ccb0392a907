/* INTER-COM -- intermediate-code generation (the paper's Table 1).
 *
 * A program line is checked against its command's syntax as it is typed
 * and, if it is right, turned into one record:
 *     [length][token][label][operands ...][0]
 * with the operand encodings of tokens.h.  Names the line would add to the
 * variable, location or label tables are only noted while parsing and are
 * registered by inter_commit() once the whole line is good, so a line with
 * an error changes nothing.
 *
 * This file: the line's scanner, its errors and inter_line / inter_commit;
 * intercom_names.c: the variable, location and label tables;
 * intercom_gen.c: the operands and Table 2's code generators. */
#include "board.h"
#include "io.h"
#include "conio.h"
#include "lang.h"
#include "intercom_p.h"

unsigned char rec[REC_MAX];
int line_label;
int err_col;
char *err_msg;
char err_text[64];

char *ic_src;           /* the line being parsed (upper case) */
int ic_pos;             /* where, 0-based */
int ic_rlen;            /* bytes of rec[] so far */
static int cur_token;

unsigned ic_pend_lab[PEND];
int ic_pend_lab_idx[PEND];
int ic_npend_lab;

/* ---- errors ------------------------------------------------------------ */
int fail(col, msg)
int col;
char *msg;
{
    if (!err_msg) {
        err_col = col;
        err_msg = msg;
    }
    return -1;
}

/* A message with a word in it, e.g. "unknown command FOO". */
int fail_word(col, msg, word)
int col;
char *msg;
char *word;
{
    char *d = err_text;
    while (*msg && d < err_text + 48)
        *d++ = *msg++;
    while (*word && d < err_text + 62)
        *d++ = *word++;
    *d = 0;
    return fail(col, err_text);
}

void inter_report(text)
char *text;
{
    int i;
    con_puts("? ");
    con_puts(text);
    con_puts("\n? ");
    for (i = 1; i < err_col; i++)
        con_putc(' ');
    con_puts("^ column ");
    con_putdec(err_col);
    con_puts(": ");
    con_puts(err_msg ? err_msg : "syntax error");
    con_puts("\n");
}

/* ---- characters and words ---------------------------------------------- */
int is_letter(c)
int c;
{
    return c >= 'A' && c <= 'Z';
}

int is_digit(c)
int c;
{
    return c >= '0' && c <= '9';
}


void sp()
{
    while (ic_src[ic_pos] == ' ' || ic_src[ic_pos] == '\t')
        ic_pos++;
}

/* The words a line's syntax uses between its operands: never a name. */
int is_keyword(w)
char *w;
{
    return str_eq(w, "TO") || str_eq(w, "STEP") || str_eq(w, "THEN") || str_eq(w, "BY");
}

/* A name: 1 to 5 letters.  A digit in it is an error (the paper's rule). */
int get_name(out)
char *out;
{
    int start, n = 0;
    sp();
    start = ic_pos;
    if (!is_letter(ic_src[ic_pos]))
        return fail(ic_pos + 1, "expected a name (letters only)");
    while (is_letter(ic_src[ic_pos]) || is_digit(ic_src[ic_pos])) {
        if (is_digit(ic_src[ic_pos]))
            return fail(ic_pos + 1, "a name is letters only: no digits");
        if (n == NAME_MAX)
            return fail(start + 1, "a name has at most 5 letters");
        out[n++] = ic_src[ic_pos++];
    }
    out[n] = 0;
    if (is_keyword(out))
        return fail_word(start + 1, "expected a name, not the keyword ", out);
    return 0;
}

/* An integer literal: 0..65485. */
int get_int(out)
unsigned *out;
{
    long v = 0;
    int start;
    sp();
    start = ic_pos;
    if (!is_digit(ic_src[ic_pos]))
        return fail(ic_pos + 1, "expected a number");
    while (is_digit(ic_src[ic_pos])) {
        if (v <= 99999L)
            v = v * 10 + (ic_src[ic_pos] - '0');
        ic_pos++;
    }
    if (is_letter(ic_src[ic_pos]))
        return fail(ic_pos + 1, "a number cannot run into letters");
    if (v > (long)INT_MAX_LIT)
        return fail(start + 1, "integers are 0..65485");
    *out = (unsigned)v;
    return 0;
}

int expect_char(c, what)
int c;
char *what;
{
    sp();
    if (ic_src[ic_pos] != c)
        return fail(ic_pos + 1, what);
    ic_pos++;
    return 0;
}

int expect_word(w, what)
char *w;
char *what;
{
    char got[8];
    int n = 0, start;
    sp();
    start = ic_pos;
    while (is_letter(ic_src[ic_pos]) && n < 7)
        got[n++] = ic_src[ic_pos++];
    got[n] = 0;
    if (!str_eq(got, w) || is_letter(ic_src[ic_pos]) || is_digit(ic_src[ic_pos])) {
        ic_pos = start;
        return fail(start + 1, what);
    }
    return 0;
}

int end_line()
{
    sp();
    if (ic_src[ic_pos])
        return fail(ic_pos + 1, "expected the end of the line");
    return 0;
}

struct command {
    char *name;
    int token;
    int (*gen)();
};

/* Table 2, from tokens.h (commands.h is generated from it). */
static struct command commands[] = {
    COMMAND_TABLE
};


/* Parse one program line (upper case, trimmed).  0: rec[] holds its record. */
int inter_line(text)
char *text;
{
    char w[14];
    int i, n = 0, start;
    unsigned number;
    ic_src = text;
    ic_pos = 0;
    err_msg = 0;
    err_col = 0;
    ic_vars.n = ic_locs.n = ic_npend_lab = 0;
    line_label = -1;
    rec[2] = NO_LABEL;
    ic_rlen = 3;
    sp();
    if (is_digit(ic_src[ic_pos])) {                      /* a label: the line's number */
        start = ic_pos;
        if (get_int(&number))
            return -1;
        i = label_ref(number, start + 1);
        if (i < 0)
            return -1;
        n = label_line(i);
        if (n) {
            char num[12];
            char *d = num + 11;
            *d = 0;
            do
                *--d = '0' + n % 10;
            while (n /= 10);
            return fail_word(start + 1, "that label is already on line ", d);
        }
        rec[2] = i;
        line_label = i;
        sp();
    }
    start = ic_pos;
    n = 0;
    while (is_letter(ic_src[ic_pos]) && n < 8)
        w[n++] = ic_src[ic_pos++];
    w[n] = 0;
    if (!n)
        return fail(ic_pos + 1, "expected a command");
    if (n == 4 && str_eq(w, "GOTO") && ic_src[ic_pos] == '(') {
        if ((ic_src[ic_pos + 1] != 'A' && ic_src[ic_pos + 1] != 'I') || ic_src[ic_pos + 2] != ')')
            return fail(ic_pos + 1, "expected GOTO(A) or GOTO(I)");
        w[4] = '(';
        w[5] = ic_src[ic_pos + 1];
        w[6] = ')';
        w[7] = 0;
        ic_pos += 3;
    }
    if (is_letter(ic_src[ic_pos]) || is_digit(ic_src[ic_pos])) {
        while ((is_letter(ic_src[ic_pos]) || is_digit(ic_src[ic_pos])) && n < 12)
            w[n++] = ic_src[ic_pos++];         /* the whole word in the message: STOP10, not STOP */
        w[n] = 0;
        return fail_word(start + 1, "unknown command ", w);
    }
    for (i = 0; commands[i].name; i++)
        if (str_eq(commands[i].name, w))
            break;
    if (!commands[i].name)
        return fail_word(start + 1, "unknown command ", w);
    cur_token = commands[i].token;
    rec[1] = cur_token;
    if ((*commands[i].gen)())
        return -1;
    if (ic_rlen >= REC_MAX)
        return fail(1, "the line is too long for one record");
    emit1(0);
    rec[0] = ic_rlen;
    return 0;
}

/* (A FOR's <var1> is registered here like any name; its old value is
 * cleared only when the program runs -- exec.c's check_fors -- so a line
 * typed and then quit with Q, or a program deleted, changes no value.) */
void inter_commit()
{
    int k;
    name_commit(&ic_vars);
    name_commit(&ic_locs);
    for (k = 0; k < ic_npend_lab; k++)
        put16(LABELS + 2 * ic_pend_lab_idx[k], ic_pend_lab[k]);
}
