/* EDITOR -- editing mode (the paper's Table 1).
 *
 * The program being edited sits in edit_buf as a store image (store.h):
 * its line count, its label table, then each line's source and record.
 * A typed line that is not an editor command goes through INTER-COM; only
 * a line without errors is stored, at the cursor.  E saves the image in
 * the CMOS store, Q leaves it as it was. */
#include "board.h"
#include "io.h"
#include "conio.h"
#include "lang.h"
#include "exec.h"

char edit_buf[EDIT_MAX];
char edit_name[NAME_MAX + 1];
int edit_used;

static int cursor;          /* the line the next typed line becomes */

static int line_bytes(img, off)
char *img;
int off;
{
    int srclen = (unsigned char)img[off];
    return 1 + srclen + (unsigned char)img[off + 1 + srclen];
}

/* Byte offset of line n (1-based); n = lines + 1 is the end of the image. */
int image_line(img, n)
char *img;
int n;
{
    int off = IMG_LINES;
    while (--n > 0)
        off += line_bytes(img, off);
    return off;
}

void list_line(img, n)
char *img;
int n;
{
    int off = image_line(img, n);
    int len = (unsigned char)img[off];
    char *s = img + off + 1;
    if (n < 100)
        con_putc(' ');
    if (n < 10)
        con_putc(' ');
    con_putdec(n);
    con_puts("  ");
    while (len--)
        con_putc(*s++);
    con_puts("\n");
}

static int lines()
{
    return get16(edit_buf);
}

static void new_image()
{
    int i;
    put16(edit_buf, 0);
    for (i = 0; i < NLABELS; i++)
        put16(edit_buf + IMG_LABELS + 2 * i, LABEL_FREE);
    edit_used = IMG_LINES;
}

static int get_number(pp, out)
char **pp;
int *out;
{
    char *p = skip_spaces(*pp);
    int v = 0, any = 0;
    while (is_digit(*p)) {
        if (v > 3000)
            return -1;
        v = v * 10 + (*p++ - '0');
        any = 1;
    }
    if (!any)
        return -1;
    *out = v;
    *pp = p;
    return 0;
}

/* "n" or "n,m" (or nothing, when `optional`): a range of existing lines. */
static int get_range(args, from, to, optional)
char *args;
int *from;
int *to;
int optional;
{
    char *p = skip_spaces(args);
    if (!*p && optional) {
        *from = 1;
        *to = lines();
        return 0;
    }
    if (get_number(&p, from))
        return -1;
    *to = *from;
    p = skip_spaces(p);
    if (*p == ',') {
        p++;
        if (get_number(&p, to))
            return -1;
    }
    if (!at_end(p))
        return -1;
    return 0;
}

static void bad_range(what)
char *what;
{
    if (!lines()) {
        con_puts("? ");
        con_puts(what);
        con_puts(": the program has no lines yet\n");
        return;
    }
    con_puts("? ");
    con_puts(what);
    con_puts(": lines 1..");
    con_putdec(lines());
    con_puts(" (the program has ");
    con_putdec(lines());
    con_puts(")\n");
}

static void cmd_delete_lines(from, to)
int from;
int to;
{
    int a, b;
    a = image_line(edit_buf, from);
    b = image_line(edit_buf, to + 1);
    mem_move(edit_buf + a, edit_buf + b, edit_used - b);
    edit_used -= b - a;
    put16(edit_buf, lines() - (to - from + 1));
    if (cursor > to)
        cursor -= to - from + 1;
    else if (cursor > from)
        cursor = from;
}

static void cmd_delete(args)
char *args;
{
    int from, to;
    if (get_range(args, &from, &to, 0) || from < 1 || to < from || to > lines()) {
        bad_range("D n[,m]");
        return;
    }
    cmd_delete_lines(from, to);
}

static void cmd_list(args)
char *args;
{
    int from, to, n;
    if (get_range(args, &from, &to, 1) || (*skip_spaces(args) && (from < 1 || to < from || to > lines()))) {
        bad_range("L [n[,m]]");
        return;
    }
    for (n = from; n <= to && n <= lines(); n++)
        list_line(edit_buf, n);
}

static void cmd_insert(args)
char *args;
{
    int n;
    char *p = args;
    if (get_number(&p, &n) || !at_end(p) || n < 1 || n > lines() + 1) {
        con_puts("? I n: n is 1..");
        con_putdec(lines() + 1);
        con_puts("\n");
        return;
    }
    cursor = n;
}

/* Store a good line (rec[] from INTER-COM) at the cursor. */
static int store_line(text)
char *text;
{
    int srclen = str_len(text);
    int need = 1 + srclen + rec[0];
    int at;
    if (edit_used + need > EDIT_MAX) {
        con_puts("? the program is full (");
        con_putdec(EDIT_MAX);
        con_puts(" bytes); nothing stored\n");
        return -1;
    }
    inter_commit();
    at = image_line(edit_buf, cursor);
    mem_move(edit_buf + at + need, edit_buf + at, edit_used - at);
    edit_buf[at] = srclen;
    mem_move(edit_buf + at + 1, text, srclen);
    mem_move(edit_buf + at + 1 + srclen, (char *)rec, rec[0]);
    edit_used += need;
    put16(edit_buf, lines() + 1);
    cursor++;
    return 0;
}

/* The arm's pose (its encoders, MLIB-C's forward kinematics) into the
 * location `name`, and "MOVE name" / "MOVES name" stored at the cursor:
 * the editor's T and TS, and TEACH's RECORD (`who` names the command in
 * a message).  0, or -1 with the reason told. */
int edit_teach(name, cmd, who)
char *name;
char *cmd;
char *who;
{
    char text[LINE_MAX + 1];
    int n = str_cat(text, str_cat(text, 0, cmd, LINE_MAX), " ", LINE_MAX);
    str_cat(text, n, name, LINE_MAX);
    if (!homed) {
        con_puts("? ");
        con_puts(who);
        con_puts(": the arm is not homed (ZERO-RETURN first)\n");
        return -1;
    }
    arm_pose();
    if (loc_store(name, kin_pose, who))
        return -1;
    if (inter_line(text)) {
        inter_report(text);
        return -1;
    }
    return store_line(text);
}

/* T loc / TS loc, as typed in the editor. */
static void teach(args, cmd)
char *args;
char *cmd;
{
    char name[NAME_MAX + 1];
    char *p = skip_spaces(args);
    int n = 0;
    while (is_letter(*p) && n < NAME_MAX)
        name[n++] = *p++;
    name[n] = 0;
    if (!n || is_letter(*p) || !at_end(p)) {
        con_puts(cmd[4] == 'S' ? "? TS loc" : "? T loc");
        con_puts(": one location name (letters, at most 5)\n");
        return;
    }
    if (!edit_teach(name, cmd, cmd[4] == 'S' ? "TS" : "T")) {
        con_puts(name);
        con_puts(" taught\n");
    }
}

/* Take the program `name` into the editor (a new one if there is none):
 * 1 if it was stored, 0 if new, -1 if it is damaged (said); the cursor
 * after its last line. */
int edit_open(name)
char *name;
{
    int i = prog_find(name), n;
    if (i >= 0 && prog_damaged(i, "EDIT"))
        return -1;
    mem_move(edit_name, name, NAME_MAX + 1);
    if (i >= 0) {
        n = get16(DIRENT(i) + DIR_BYTES);
        mem_move(edit_buf, ST(get16(DIRENT(i) + DIR_OFFSET)), n);
        edit_used = n;
    } else
        new_image();
    cursor = lines() + 1;
    return i >= 0;
}

/* Save the program in the editor into the store (E): 0, or -1 (told). */
int edit_save()
{
    int n;
    image_sweep_labels(edit_buf);
    if (prog_save(edit_name, edit_buf, edit_used))
        return -1;
    store_sweep();
    con_puts(edit_name);
    con_puts(" saved: ");
    con_count(lines(), "line");
    con_puts(", ");
    con_count(edit_used, "byte");
    con_puts("\n");
    n = image_lost_label(edit_buf);
    if (n >= 0) {
        con_puts("  (no line has label ");
        con_putdec(n);
        con_puts(": RUN stops at a jump to it)\n");
    }
    if (lines() > MAX_LINES) {
        con_puts("  (RUN takes programs of up to ");
        con_putdec(MAX_LINES);
        con_puts(" lines: this one is stored, and RUN will refuse it)\n");
    }
    return 0;
}

/* The cursor to the end, for lines appended (TEACH's RECORD). */
void edit_to_end()
{
    cursor = lines() + 1;
}

/* Take the last line back (TEACH's DELETE). */
void edit_drop_last()
{
    if (lines())
        cmd_delete_lines(lines(), lines());
}

static void prompt()
{
    if (cursor < 100)
        con_putc(' ');
    if (cursor < 10)
        con_putc(' ');
    con_putdec(cursor);
    con_puts("* ");
}

void editor(name)
char *name;
{
    int n;
    char *args;
    n = edit_open(name);
    if (n < 0)
        return;
    if (n) {
        con_puts("EDIT ");
        con_puts(name);
        con_puts(": ");
        con_count(lines(), "line");
        con_puts("\n");
    } else {
        con_puts("EDIT ");
        con_puts(name);
        con_puts(": new program\n");
    }
    for (;;) {
        prompt();
        con_getline(line, LINE_MAX);
        args = skip_spaces(line);
        for (n = 0; args[n]; n++)
            if (args[n] >= 'a' && args[n] <= 'z')
                args[n] -= 'a' - 'A';
        n = str_len(args);
        while (n > 0 && (args[n - 1] == ' ' || args[n - 1] == '\t'))
            args[--n] = 0;
        if (!n)
            continue;
        /* Editor commands are single letters (and TS), alone or before a space. */
        if ((n == 1 || args[1] == ' ') && (args[0] == 'D' || args[0] == 'L' || args[0] == 'I' ||
                                             args[0] == 'Q' || args[0] == 'E' || args[0] == 'T')) {
            switch (args[0]) {
            case 'D': cmd_delete(args + 1); break;
            case 'L': cmd_list(args + 1); break;
            case 'I': cmd_insert(args + 1); break;
            case 'Q':
                store_sweep();      /* names only the discarded lines used are free again */
                con_puts("Quit: ");
                con_puts(name);
                con_puts(" left as it was\n");
                return;
            case 'E':
                if (edit_save() == 0)
                    return;
                break;
            case 'T':
                teach(args + 1, "MOVE");
                break;
            }
            continue;
        }
        if (args[0] == 'T' && args[1] == 'S' && (n == 2 || args[2] == ' ')) {
            teach(args + 2, "MOVES");
            continue;
        }
        if (inter_line(args))
            inter_report(args);
        else
            store_line(args);
    }
}
