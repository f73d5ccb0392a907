/* INTER-COM: a record's operands (tokens.h's encodings) and the code
 * generators of Table 2, one per command (their table: intercom.c). */
#include "board.h"
#include "io.h"
#include "conio.h"
#include "lang.h"
#include "intercom_p.h"

/* ---- operands ------------------------------------------------------------ */
void emit1(b)
int b;
{
    rec[ic_rlen++] = b;
}

void emit2(v)
unsigned v;
{
    rec[ic_rlen++] = v >> 8;
    rec[ic_rlen++] = v & 0xFF;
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
    start = ic_pos;
    if (is_digit(ic_src[ic_pos])) {
        if (get_int(out))
            return -1;
        if (*out < lo || *out > hi)
            return fail(start + 1, range);
        return 0;
    }
    if (!is_letter(ic_src[ic_pos]))
        return fail(ic_pos + 1, "expected a number or a variable");
    if (get_name(name))
        return -1;
    i = name_ref(&ic_vars, name, start + 1);
    if (i < 0)
        return -1;
    *out = VAR_BASE + i;
    return 0;
}

int val(lo, hi, range)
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

int any_val()
{
    return val(0, INT_MAX_LIT, "");
}

/* sval: a sign byte, then a val. */
int sval(lo, hi, range)
unsigned lo;
unsigned hi;
char *range;
{
    int neg = 0;
    sp();
    if (ic_src[ic_pos] == '-' || ic_src[ic_pos] == '+') {
        neg = ic_src[ic_pos] == '-';
        ic_pos++;
    }
    emit1(neg);
    return val(lo, hi, range);
}

int var_operand()
{
    char name[NAME_MAX + 1];
    int i, start;
    sp();
    start = ic_pos;
    if (get_name(name))
        return -1;
    i = name_ref(&ic_vars, name, start + 1);
    if (i < 0)
        return -1;
    emit1(i);
    return i;
}

int loc_operand()
{
    char name[NAME_MAX + 1];
    int i, start;
    sp();
    start = ic_pos;
    if (!is_letter(ic_src[ic_pos]))
        return fail(ic_pos + 1, "expected a location name");
    if (get_name(name))
        return -1;
    i = name_ref(&ic_locs, name, start + 1);
    if (i < 0)
        return -1;
    emit1(i);
    return 0;
}

int label_operand()
{
    unsigned n;
    int i, start;
    sp();
    start = ic_pos;
    if (!is_digit(ic_src[ic_pos]))
        return fail(ic_pos + 1, "expected a label (a line label number)");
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
    while (ic_src[ic_pos])
        ic_pos++;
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
    if (expect_char('=', "expected '='") || any_val() || expect_word("TO", "expected TO") || any_val())
        return -1;
    sp();
    if (ic_src[ic_pos]) {
        if (expect_word("STEP", "expected STEP or the end of the line") || any_val())
            return -1;
    }
    return end_line();
}

int inter_gan()                             /* GAIN axis, kp, ki, kd */
{
    /* (a number is checked here, as RUN would; a variable's value at RUN) */
    return val(1, 4, "axes are 1..4 (J1, J2, Z, J4)") || expect_char(',', "expected ','") ||
           val(0, 127, "kp is 0..127") || expect_char(',', "expected ','") || val(0, 8, "ki is 0..8") ||
           expect_char(',', "expected ','") || val(0, 127, "kd is 0..127") || end_line();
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
    if (ic_src[ic_pos] == '=')
        rel = 1, ic_pos++;
    else if (ic_src[ic_pos] == '<' && ic_src[ic_pos + 1] == '>')
        rel = 2, ic_pos += 2;
    else if (ic_src[ic_pos] == '<' && ic_src[ic_pos + 1] == '=')
        rel = 5, ic_pos += 2;
    else if (ic_src[ic_pos] == '>' && ic_src[ic_pos + 1] == '=')
        rel = 6, ic_pos += 2;
    else if (ic_src[ic_pos] == '<')
        rel = 3, ic_pos++;
    else if (ic_src[ic_pos] == '>')
        rel = 4, ic_pos++;
    else
        return fail(ic_pos + 1, "expected =, <>, <, >, <= or >=");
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
    if (!ic_src[ic_pos])
        return 0;
    switch (ic_src[ic_pos]) {
    case '+': op = 1; break;
    case '-': op = 2; break;
    case '*': op = 3; break;
    case '/': op = 4; break;
    default:
        return fail(ic_pos + 1, "expected +, -, *, / or the end of the line");
    }
    ic_pos++;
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

