/* INTER-COM -- intermediate-code generation (the paper's Table 1).
 *
 * A program line is checked against its command's syntax as it is typed
 * and, if it is right, turned into one record:
 *     [length][token][label][operands ...][0]
 * with the operand encodings of tokens.h.  Names the line would add to the
 * variable, location or label tables are only noted while parsing and are
 * registered by inter_commit() once the whole line is good, so a line with
 * an error changes nothing. */
#include "board.h"
#include "io.h"
#include "conio.h"
#include "lang.h"

unsigned char rec[REC_MAX];
int line_label;
int err_col;
char *err_msg;
char err_text[64];

static char *src;           /* the line being parsed (upper case) */
static int pos;             /* where, 0-based */
static int rlen;            /* bytes of rec[] so far */
static int cur_token;

#define PEND 8
static unsigned pend_lab[PEND];
static int pend_lab_idx[PEND];
static int npend_lab;
static int for_clear;       /* FOR's <var1>: its value is cleared to NULL */

/* ---- errors ------------------------------------------------------------ */
static int fail(col, msg)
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
static int fail_word(col, msg, word)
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

int name_eq(a, b)
char *a;
char *b;
{
    int i;
    for (i = 0; i <= NAME_MAX; i++) {
        if (a[i] != b[i])
            return 0;
        if (!a[i])
            return 1;
    }
    return 1;
}

static void sp()
{
    while (src[pos] == ' ' || src[pos] == '\t')
        pos++;
}

static int keyword(w)
char *w;
{
    return name_eq(w, "TO") || name_eq(w, "STEP") || name_eq(w, "THEN") || name_eq(w, "BY");
}

/* A name: 1 to 5 letters.  A digit in it is an error (the paper's rule). */
static int get_name(out)
char *out;
{
    int start, n = 0;
    sp();
    start = pos;
    if (!is_letter(src[pos]))
        return fail(pos + 1, "expected a name (letters only)");
    while (is_letter(src[pos]) || is_digit(src[pos])) {
        if (is_digit(src[pos]))
            return fail(pos + 1, "a name is letters only: no digits");
        if (n == NAME_MAX)
            return fail(start + 1, "a name has at most 5 letters");
        out[n++] = src[pos++];
    }
    out[n] = 0;
    if (keyword(out))
        return fail_word(start + 1, "expected a name, not the keyword ", out);
    return 0;
}

/* An integer literal: 0..65485. */
static int get_int(out)
unsigned *out;
{
    long v = 0;
    int start;
    sp();
    start = pos;
    if (!is_digit(src[pos]))
        return fail(pos + 1, "expected a number");
    while (is_digit(src[pos])) {
        if (v <= 99999L)
            v = v * 10 + (src[pos] - '0');
        pos++;
    }
    if (is_letter(src[pos]))
        return fail(pos + 1, "a number cannot run into letters");
    if (v > (long)INT_MAX_LIT)
        return fail(start + 1, "integers are 0..65485");
    *out = (unsigned)v;
    return 0;
}

static int expect_char(c, what)
int c;
char *what;
{
    sp();
    if (src[pos] != c)
        return fail(pos + 1, what);
    pos++;
    return 0;
}

static int expect_word(w, what)
char *w;
char *what;
{
    char got[8];
    int n = 0, start;
    sp();
    start = pos;
    while (is_letter(src[pos]) && n < 7)
        got[n++] = src[pos++];
    got[n] = 0;
    if (!name_eq(got, w) || is_letter(src[pos]) || is_digit(src[pos])) {
        pos = start;
        return fail(start + 1, what);
    }
    return 0;
}

static int end_line()
{
    sp();
    if (src[pos])
        return fail(pos + 1, "expected the end of the line");
    return 0;
}

/* ---- the tables: look up, or note a new name ---------------------------- */
/* The variable and location tables, and the names a line would add. */
struct names {
    int base;                          /* the table's offset in the store */
    int count;
    int size;                          /* bytes per entry; the name comes first */
    char *full;                        /* the message when no slot is left */
    char pend[PEND][NAME_MAX + 1];
    int idx[PEND];
    int n;
};

static struct names vars = {ST_VARS, NVARS, VAR_SIZE, "the variable table is full (50): "};
static struct names locs = {ST_LOCS, NLOCS, LOC_SIZE, "the location table is full (50): "};

#define ENTRY(t, i) ST((t)->base + (i) * (t)->size)

static int table_find(t, name)
struct names *t;
char *name;
{
    int i;
    for (i = 0; i < t->count; i++)
        if (ENTRY(t, i)[0] && name_eq(ENTRY(t, i), name))
            return i;
    return -1;
}

int var_find(name)
char *name;
{
    return table_find(&vars, name);
}

int loc_find(name)
char *name;
{
    return table_find(&locs, name);
}

int loc_defined(i)
int i;
{
    return LOC(i)[LOC_FLAGS] & 1;
}

static int slot_pending(idx, list, n)
int idx;
int *list;
int n;
{
    int k;
    for (k = 0; k < n; k++)
        if (list[k] == idx)
            return 1;
    return 0;
}

static int copy_name(dst, s)
char *dst;
char *s;
{
    int i;
    for (i = 0; i <= NAME_MAX; i++)
        dst[i] = i < NAME_MAX && *s ? *s++ : 0;
    return 0;
}

/* The index `name` has, or will have once the line is stored. */
static int name_ref(t, name, col)
struct names *t;
char *name;
int col;
{
    int i, k;
    i = table_find(t, name);
    if (i >= 0)
        return i;
    for (k = 0; k < t->n; k++)
        if (name_eq(t->pend[k], name))
            return t->idx[k];
    for (i = 0; i < t->count; i++)
        if (!ENTRY(t, i)[0] && !slot_pending(i, t->idx, t->n))
            break;
    if (i == t->count || t->n == PEND)
        return fail_word(col, t->full, name);
    copy_name(t->pend[t->n], name);
    t->idx[t->n++] = i;
    return i;
}

/* Register the noted names: fresh entries, the name first. */
static void name_commit(t)
struct names *t;
{
    int k;
    char *e;
    for (k = 0; k < t->n; k++) {
        e = ENTRY(t, t->idx[k]);
        mem_set(e, 0, t->size);            /* a variable's value is NULL, a location unset */
        copy_name(e, t->pend[k]);
    }
}

#define LABELS (edit_buf + IMG_LABELS)

static int label_ref(n, col)
unsigned n;
int col;
{
    int i, k;
    for (i = 0; i < NLABELS; i++)
        if (get16(LABELS + 2 * i) == n)
            return i;
    for (k = 0; k < npend_lab; k++)
        if (pend_lab[k] == n)
            return pend_lab_idx[k];
    for (i = 0; i < NLABELS; i++)
        if (get16(LABELS + 2 * i) == LABEL_FREE && !slot_pending(i, pend_lab_idx, npend_lab))
            break;
    if (i == NLABELS || npend_lab == PEND)
        return fail(col, "the label table is full (50 labels)");
    pend_lab[npend_lab] = n;
    pend_lab_idx[npend_lab++] = i;
    return i;
}

/* The line number of the line whose record carries label index idx, or 0. */
static int label_line(idx)
int idx;
{
    int n, lines = get16(edit_buf);
    char *p;
    for (n = 1; n <= lines; n++) {
        p = edit_buf + image_line(edit_buf, n);
        if ((unsigned char)p[1 + (unsigned char)p[0] + 2] == idx)
            return n;
    }
    return 0;
}

/* ---- operands ------------------------------------------------------------ */
static void emit1(b)
int b;
{
    rec[rlen++] = b;
}

static void emit2(v)
unsigned v;
{
    rec[rlen++] = v >> 8;
    rec[rlen++] = v & 0xFF;
}

/* val: an integer, or a variable (65486 + index).  A literal outside lo..hi
 * is refused with `range` as the message. */
static int get_val_in(out, lo, hi, range)
unsigned *out;
unsigned lo;
unsigned hi;
char *range;
{
    char name[NAME_MAX + 1];
    int i, start;
    sp();
    start = pos;
    if (is_digit(src[pos])) {
        if (get_int(out))
            return -1;
        if (*out < lo || *out > hi)
            return fail(start + 1, range);
        return 0;
    }
    if (!is_letter(src[pos]))
        return fail(pos + 1, "expected a number or a variable");
    if (get_name(name))
        return -1;
    i = name_ref(&vars, name, start + 1);
    if (i < 0)
        return -1;
    *out = VAR_BASE + i;
    return 0;
}

static int val(lo, hi, range)
unsigned lo;
unsigned hi;
char *range;
{
    unsigned v;
    if (get_val_in(&v, lo, hi, range))
        return -1;
    emit2(v);
    return 0;
}

static int any_val()
{
    return val(0, INT_MAX_LIT, "");
}

/* sval: a sign byte, then a val. */
static int sval(lo, hi, range)
unsigned lo;
unsigned hi;
char *range;
{
    int neg = 0;
    sp();
    if (src[pos] == '-' || src[pos] == '+') {
        neg = src[pos] == '-';
        pos++;
    }
    emit1(neg);
    return val(lo, hi, range);
}

static int var_operand()
{
    char name[NAME_MAX + 1];
    int i, start;
    sp();
    start = pos;
    if (get_name(name))
        return -1;
    i = name_ref(&vars, name, start + 1);
    if (i < 0)
        return -1;
    emit1(i);
    return i;
}

static int loc_operand()
{
    char name[NAME_MAX + 1];
    int i, start;
    sp();
    start = pos;
    if (!is_letter(src[pos]))
        return fail(pos + 1, "expected a location name");
    if (get_name(name))
        return -1;
    i = name_ref(&locs, name, start + 1);
    if (i < 0)
        return -1;
    emit1(i);
    return 0;
}

static int label_operand()
{
    unsigned n;
    int i, start;
    sp();
    start = pos;
    if (!is_digit(src[pos]))
        return fail(pos + 1, "expected a label (a line label number)");
    if (get_int(&n))
        return -1;
    i = label_ref(n, start + 1);
    if (i < 0)
        return -1;
    emit1(i);
    return 0;
}

/* ---- the code generators of Table 2 ----------------------------------- */
static int no_operands()
{
    return end_line();
}

int inter_cl()  { return no_operands(); }   /* CLOSE, CLOSEI */
int inter_opa() { return no_operands(); }   /* OPEN */
int inter_opi() { return no_operands(); }   /* OPENI */
int inter_pau() { return no_operands(); }   /* PAUSE */
int inter_rdy() { return no_operands(); }   /* READY */
int inter_rtn() { return no_operands(); }   /* RETURN */
int inter_stp() { return no_operands(); }   /* STOP */

int inter_rem()                             /* REMARK text: the text stays in the source */
{
    while (src[pos])
        pos++;
    return 0;
}

int inter_dly()                             /* DELAY t (x 10 ms) */
{
    return any_val() || end_line();
}

int inter_dwn()                             /* DOWN d (x 0.1 mm) */
{
    return val(0, 2000, "the quill travels 0..200 mm: 0..2000") || end_line();
}

int inter_up()                              /* UP d (x 0.1 mm) */
{
    return val(0, 2000, "the quill travels 0..200 mm: 0..2000") || end_line();
}

/* FOR <var1> = <var2> TO <var3> [STEP <var4>]: the paper's Fig. 3. */
int inter_for()
{
    int v = var_operand();
    if (v < 0)
        return -1;
    for_clear = v;
    if (expect_char('=', "expected '='") || any_val() || expect_word("TO", "expected TO") || any_val())
        return -1;
    sp();
    if (src[pos]) {
        if (expect_word("STEP", "expected STEP or the end of the line") || any_val())
            return -1;
    }
    return end_line();
}

int inter_gan()                             /* GAIN axis, kp, ki, kd */
{
    return val(1, 4, "axes are 1..4 (J1, J2, Z, J4)") || expect_char(',', "expected ','") ||
           any_val() || expect_char(',', "expected ','") || any_val() ||
           expect_char(',', "expected ','") || any_val() || end_line();
}

int inter_get() { return loc_operand() || end_line(); }   /* GETP loc */
int inter_mov() { return loc_operand() || end_line(); }   /* MOVE loc */
int inter_mvp() { return loc_operand() || end_line(); }   /* MOVEP loc */
int inter_mvs() { return loc_operand() || end_line(); }   /* MOVES loc */
int inter_vpt() { return loc_operand() || end_line(); }   /* VPNT loc */
int inter_gos() { return label_operand() || end_line(); } /* GOSUB label */
int inter_got() { return label_operand() || end_line(); } /* GOTO label */

int inter_goa()                             /* GOTO(A) n: an absolute line number */
{
    return val(1, INT_MAX_LIT, "line numbers start at 1") || end_line();
}

int inter_goi()                             /* GOTO(I) v: to the label whose number is in v */
{
    return var_operand() < 0 || end_line();
}

int inter_if()                              /* IF a rel b THEN label */
{
    int rel = 0;
    if (any_val())
        return -1;
    sp();
    if (src[pos] == '=')
        rel = 1, pos++;
    else if (src[pos] == '<' && src[pos + 1] == '>')
        rel = 2, pos += 2;
    else if (src[pos] == '<' && src[pos + 1] == '=')
        rel = 5, pos += 2;
    else if (src[pos] == '>' && src[pos + 1] == '=')
        rel = 6, pos += 2;
    else if (src[pos] == '<')
        rel = 3, pos++;
    else if (src[pos] == '>')
        rel = 4, pos++;
    else
        return fail(pos + 1, "expected =, <>, <, >, <= or >=");
    emit1(rel);
    return any_val() || expect_word("THEN", "expected THEN") || label_operand() || end_line();
}

int inter_ifs()                             /* IFSIG n THEN label (-n: input off) */
{
    return sval(1, 8, "external inputs are 1..8") || expect_word("THEN", "expected THEN") ||
           label_operand() || end_line();
}

int inter_mvt()                             /* XMOVE loc, n */
{
    return loc_operand() || expect_char(',', "expected ','") ||
           val(1, 8, "external inputs are 1..8") || end_line();
}

int inter_nxt()                             /* NEXT v */
{
    return var_operand() < 0 || end_line();
}

int inter_set()                             /* SET a = b (locations) */
{
    return loc_operand() || expect_char('=', "expected '='") || loc_operand() || end_line();
}

int inter_sei()                             /* SETI v = x [op y] */
{
    int op = 0;
    if (var_operand() < 0 || expect_char('=', "expected '='") || any_val())
        return -1;
    sp();
    if (!src[pos])
        return 0;
    switch (src[pos]) {
    case '+': op = 1; break;
    case '-': op = 2; break;
    case '*': op = 3; break;
    case '/': op = 4; break;
    default:
        return fail(pos + 1, "expected +, -, *, / or the end of the line");
    }
    pos++;
    emit1(op);
    return any_val() || end_line();
}

int inter_sht()                             /* SHIFT loc BY dx, dy, dz (x 0.1 mm, signed) */
{
    return loc_operand() || expect_word("BY", "expected BY") ||
           sval(0, INT_MAX_LIT, "") || expect_char(',', "expected ','") ||
           sval(0, INT_MAX_LIT, "") || expect_char(',', "expected ','") ||
           sval(0, INT_MAX_LIT, "") || end_line();
}

int inter_sig()                             /* SIGNAL n (-n: off) */
{
    return sval(1, 8, "external outputs are 1..8") || end_line();
}

int inter_spd()                             /* SPEED n, % */
{
    return val(1, 100, "SPEED is 1..100 %") || end_line();
}

struct command {
    char *name;
    int token;
    int (*gen)();
};

static struct command commands[] = {
    {"CLOSE", TK_CLOSE, inter_cl},    {"CLOSEI", TK_CLOSEI, inter_cl},
    {"DELAY", TK_DELAY, inter_dly},   {"DOWN", TK_DOWN, inter_dwn},
    {"FOR", TK_FOR, inter_for},       {"GAIN", TK_GAIN, inter_gan},
    {"GETP", TK_GETP, inter_get},     {"GOSUB", TK_GOSUB, inter_gos},
    {"GOTO", TK_GOTO, inter_got},     {"GOTO(A)", TK_GOTOA, inter_goa},
    {"GOTO(I)", TK_GOTOI, inter_goi}, {"IF", TK_IF, inter_if},
    {"IFSIG", TK_IFSIG, inter_ifs},   {"MOVE", TK_MOVE, inter_mov},
    {"XMOVE", TK_XMOVE, inter_mvt},   {"MOVEP", TK_MOVEP, inter_mvp},
    {"MOVES", TK_MOVES, inter_mvs},   {"NEXT", TK_NEXT, inter_nxt},
    {"OPEN", TK_OPEN, inter_opa},     {"OPENI", TK_OPENI, inter_opi},
    {"PAUSE", TK_PAUSE, inter_pau},   {"READY", TK_READY, inter_rdy},
    {"REMARK", TK_REMARK, inter_rem}, {"RETURN", TK_RETURN, inter_rtn},
    {"SET", TK_SET, inter_set},       {"SETI", TK_SETI, inter_sei},
    {"SHIFT", TK_SHIFT, inter_sht},   {"SIGNAL", TK_SIGNAL, inter_sig},
    {"SPEED", TK_SPEED, inter_spd},   {"STOP", TK_STOP, inter_stp},
    {"UP", TK_UP, inter_up},          {"VPNT", TK_VPNT, inter_vpt},
    {0, 0, 0}
};

static int str_eq(a, b)
char *a;
char *b;
{
    while (*a && *a == *b)
        a++, b++;
    return *a == *b;
}

/* Parse one program line (upper case, trimmed).  0: rec[] holds its record. */
int inter_line(text)
char *text;
{
    char w[10];
    int i, n = 0, start;
    unsigned number;
    src = text;
    pos = 0;
    err_msg = 0;
    err_col = 0;
    vars.n = locs.n = npend_lab = 0;
    for_clear = -1;
    line_label = -1;
    rec[2] = NO_LABEL;
    rlen = 3;
    sp();
    if (is_digit(src[pos])) {                      /* a label: the line's number */
        start = pos;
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
    start = pos;
    n = 0;
    while (is_letter(src[pos]) && n < 8)
        w[n++] = src[pos++];
    w[n] = 0;
    if (!n)
        return fail(pos + 1, "expected a command");
    if (n == 4 && str_eq(w, "GOTO") && src[pos] == '(') {
        if ((src[pos + 1] != 'A' && src[pos + 1] != 'I') || src[pos + 2] != ')')
            return fail(pos + 1, "expected GOTO(A) or GOTO(I)");
        w[4] = '(';
        w[5] = src[pos + 1];
        w[6] = ')';
        w[7] = 0;
        pos += 3;
    }
    if (is_letter(src[pos]) || is_digit(src[pos]))
        return fail_word(start + 1, "unknown command ", w);
    for (i = 0; commands[i].name; i++)
        if (str_eq(commands[i].name, w))
            break;
    if (!commands[i].name)
        return fail_word(start + 1, "unknown command ", w);
    cur_token = commands[i].token;
    rec[1] = cur_token;
    if ((*commands[i].gen)())
        return -1;
    if (rlen >= REC_MAX)
        return fail(1, "the line is too long for one record");
    emit1(0);
    rec[0] = rlen;
    return 0;
}

void inter_commit()
{
    int k;
    char *v;
    name_commit(&vars);
    name_commit(&locs);
    if (for_clear >= 0) {                          /* FOR: <var1>'s old value is cleared */
        v = VAR(for_clear);
        put16(v + VAR_VALUE, 0);
        v[VAR_SET] = 0;
    }
    for (k = 0; k < npend_lab; k++)
        put16(LABELS + 2 * pend_lab_idx[k], pend_lab[k]);
}
