/* intercom.h -- INTER-COM (Table 1): the syntax checker and intermediate
 * code generator (intercom.c), the name tables, and Table 2's code
 * generators (intercom_gen.c; their prototypes generated from tokens.h). */
#ifndef INTERCOM_H
#define INTERCOM_H

#include "commands.h"

/* Parse one program line into its record. */
int inter_line(char *text);  /* 0 ok: rec[] and the pending names are ready */
void inter_commit(void);     /* register the line's new names and labels */
extern unsigned char rec[];  /* the record of the last good line */
extern int line_label;       /* label index of the last good line, or -1 */
extern int err_col;          /* 1-based column of the first error */
extern char *err_msg;
extern char err_text[];      /* the message, when it needs a name or number in it (64) */
void inter_report(char *text);

/* names and tables */
int is_letter(int c);
int is_digit(int c);
int is_keyword(char *w);     /* TO, STEP, THEN, BY: not names */
int var_find(char *name);
int loc_find(char *name);
int loc_defined(int i);
int loc_damaged(int i);            /* its check failed at power-on (LSET it again) */

#endif
