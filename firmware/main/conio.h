/* conio.h -- console text output on top of io.s. */
#ifndef CONIO_H
#define CONIO_H

void con_puts(char *s);
void con_putdec(unsigned v);
void con_puthex(unsigned v, int digits);
int con_getline(char *buf, int max);   /* a line longer than max: refused, "" */
void con_count(unsigned n, char *one);

#endif
