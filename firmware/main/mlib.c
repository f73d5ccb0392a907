/* MLIB-C -- algorithms and arithmetic (the paper's Table 1).  For now the
 * number formats of the monitor (signed fixed-point decimals), byte order
 * helpers and memory moves; kinematics and path planning join it with
 * execution mode. */
#include "io.h"
#include "conio.h"
#include "lang.h"

unsigned get16(p)
char *p;
{
    return (unsigned char)p[0] | (unsigned)(unsigned char)p[1] << 8;
}

void put16(p, v)
char *p;
unsigned v;
{
    p[0] = v & 0xFF;
    p[1] = v >> 8;
}

long get32(p)
char *p;
{
    return (long)get16(p) | (long)get16(p + 2) << 16;
}

void put32(p, v)
char *p;
long v;
{
    put16(p, (unsigned)(v & 0xFFFFL));
    put16(p + 2, (unsigned)((v >> 16) & 0xFFFFL));
}

/* Overlapping moves, either way. */
void mem_move(dst, src, n)
char *dst;
char *src;
int n;
{
    if (dst < src)
        while (n-- > 0)
            *dst++ = *src++;
    else {
        dst += n;
        src += n;
        while (n-- > 0)
            *--dst = *--src;
    }
}

void mem_set(dst, c, n)
char *dst;
int c;
int n;
{
    while (n-- > 0)
        *dst++ = c;
}

int str_len(s)
char *s;
{
    int n = 0;
    while (*s++)
        n++;
    return n;
}

/* A signed decimal with at most `decimals` digits after the point, scaled:
 * "-12.5" with 2 decimals is -1250.  Returns 0, or -1 if it is not one. */
int parse_fixed(pp, out, decimals)
char **pp;
long *out;
int decimals;
{
    char *p = skip_spaces(*pp);
    int neg = 0, digits = 0, d = 0;
    long v = 0;
    if (*p == '-' || *p == '+')
        neg = *p++ == '-';
    while (is_digit(*p)) {
        if (v > 9999999L)
            return -1;
        v = v * 10 + (*p++ - '0');
        digits++;
    }
    if (*p == '.') {
        p++;
        while (is_digit(*p)) {
            if (d == decimals)
                return -1;
            v = v * 10 + (*p++ - '0');
            d++;
            digits++;
        }
    }
    if (!digits)
        return -1;
    while (d++ < decimals)
        v *= 10;
    *out = neg ? -v : v;
    *pp = p;
    return 0;
}

void put_long(v)
long v;
{
    char buf[12];
    int i = 0;
    if (v < 0) {
        con_putc('-');
        v = -v;
    }
    do {
        buf[i++] = '0' + (int)(v % 10);
        v /= 10;
    } while (v);
    while (i)
        con_putc(buf[--i]);
}

/* A scaled value as a decimal: put_fixed(-1250, 2) prints -12.50. */
void put_fixed(v, decimals)
long v;
int decimals;
{
    long scale = 1;
    int i;
    for (i = 0; i < decimals; i++)
        scale *= 10;
    if (v < 0) {
        con_putc('-');
        v = -v;
    }
    put_long(v / scale);
    if (decimals) {
        long frac = v % scale;
        con_putc('.');
        for (i = decimals - 1; i >= 0; i--) {
            long p = 1;
            int k;
            for (k = 0; k < i; k++)
                p *= 10;
            con_putc('0' + (int)(frac / p % 10));
        }
    }
}
