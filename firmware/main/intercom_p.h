/* intercom_p.h -- what INTER-COM's three files (intercom.c, intercom_names.c,
 * intercom_gen.c) share: the line being parsed, the tables' pending names,
 * and the scanner's and the operands' routines.  Not for other modules. */
#ifndef INTERCOM_P_H
#define INTERCOM_P_H

#define PEND 8                    /* names one line may add to a table */

extern char *ic_src;              /* the line being parsed (upper case) */
extern int ic_pos;                /* where, 0-based */
extern int ic_rlen;               /* bytes of rec[] so far */
extern unsigned ic_pend_lab[PEND];
extern int ic_pend_lab_idx[PEND];
extern int ic_npend_lab;

/* The variable and location tables, and the names a line would add. */
struct names {
    int base;                          /* the table's offset in the store */
    int count;
    int size;                          /* bytes per entry; the name comes first */
    int check;                         /* where its check byte is (store.h) */
    char *full;                        /* the message when no slot is left */
    char pend[PEND][NAME_MAX + 1];
    int idx[PEND];
    int n;
};
extern struct names ic_vars, ic_locs;

/* the scanner (intercom.c): 0, or -1 with err_col / err_msg set */
int fail(int col, char *msg);
int fail_word(int col, char *msg, char *word);
void sp(void);
int get_name(char *out);
int get_int(unsigned *out);
int expect_char(int c, char *what);
int expect_word(char *w, char *what);
int end_line(void);

/* the tables (intercom_names.c); the program's labels are in the editor's image */
#define LABELS (edit_buf + IMG_LABELS)
int name_ref(struct names *t, char *name, int col);
int label_ref(unsigned n, int col);
void name_commit(struct names *t);
int label_line(int idx);

/* the operands (intercom_gen.c) */
void emit1(int b);
void emit2(unsigned v);
int val(unsigned lo, unsigned hi, char *range);
int any_val(void);
int sval(unsigned lo, unsigned hi, char *range);
int var_operand(void);
int loc_operand(void);
int label_operand(void);

#endif
