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
int con_getline(buf, max)
char *buf;
int max;
{
    int n = 0;
    int c;
    for (;;) {
        c = con_getc();
        if (c == CR) {
            con_puts("\n");
            buf[n] = 0;
            return n;
        }
        if (c == BS || c == DEL) {
            if (n > 0) {
                n--;
                con_puts("\b \b");
            }
        } else if (c == NAK) {
            while (n > 0) {
                n--;
                con_puts("\b \b");
            }
        } else if (c >= ' ' && c < DEL) {
            if (n < max) {
                buf[n++] = c;
                con_putc(c);
            } else
                con_putc(BEL);
        }
    }
}
