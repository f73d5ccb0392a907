/* conio.c -- console text: strings, numbers, and line input with echo. */
#include "io.h"
#include "conio.h"
#include "mlib.h"

#define BS   0x08
#define DEL  0x7F
#define CR   0x0D
#define LF   0x0A
#define NAK  0x15   /* Ctrl-U: erase the line */
#define BEL  0x07

void con_puts(s)
char *s;
{
    while (*s) {
        if (*s == '\n')
            con_putc(CR);
        con_putc(*s++);
    }
}

/* An unsigned number in decimal: MLIB-C's one decimal printer does it. */
void con_putdec(v)
unsigned v;
{
    put_long((long)v);
}

void con_puthex(v, digits)
unsigned v;
int digits;
{
    while (digits--)
        con_putc("0123456789ABCDEF"[(v >> (digits * 4)) & 15]);
}

/* Read one line: printable characters are echoed, BS/DEL rub out the last
 * one, Ctrl-U the whole line, RETURN ends it.  A full buffer rings the
 * bell instead of storing more.  Returns the length. */
/* "1 line", "2 lines": n and the word, plural unless n is 1. */
void con_count(n, one)
unsigned n;
char *one;
{
    con_putdec(n);
    con_putc(' ');
    con_puts(one);
    if (n != 1)
        con_putc('s');
}

int con_getline(buf, max)
char *buf;
int max;
{
    int n = 0, over = 0;
    int c;
    for (;;) {
        c = con_getc();
        if (c == CR) {
            con_puts("\n");
            if (over) {
                con_puts("? the line is longer than ");
                con_putdec(max);
                con_puts(" characters: not taken (nothing of it is stored)\n");
                n = 0;
            }
            buf[n] = 0;
            return n;
        }
        if (c == BS || c == DEL) {
            if (n > 0) {
                n--;
                con_puts("\b \b");
            }
        } else if (c == NAK) {
            over = 0;
            while (n > 0) {
                n--;
                con_puts("\b \b");
            }
        } else if (c >= ' ' && c < DEL) {
            if (n < max) {
                buf[n++] = c;
                con_putc(c);
            } else {
                con_putc(BEL);             /* (the rest is not echoed; at CR the line is refused) */
                over = 1;
            }
        }
    }
}
