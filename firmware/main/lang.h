/* lang.h -- what the language's modules share: the store's tables (in the
 * CMOS RAM, see store.h), the editor's program buffer, and the parser's
 * error report. */
#ifndef LANG_H
#define LANG_H

#include "store.h"
#include "tokens.h"

#define LINE_MAX 72
#define EDIT_MAX 6000         /* the program being edited, in store image form */
#define REC_MAX  24

/* The store, at NV_BASE in the data segment. */
extern char *store;
#define ST(off)      (store + (off))
#define VAR(i)       ST(ST_VARS + (i) * VAR_SIZE)
#define LOC(i)       ST(ST_LOCS + (i) * LOC_SIZE)
#define DIRENT(i)    ST(ST_DIR + (i) * DIR_SIZE)

/* The program in the editor: a store image (store.h), EDIT_MAX bytes. */
extern char edit_buf[];
extern char edit_name[];
extern int edit_used;        /* bytes of edit_buf in use */

/* INTER-COM: parse one program line into its record. */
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
int name_eq(char *a, char *b);
int var_find(char *name);
int loc_find(char *name);
int loc_defined(int i);

/* MLIB-C: arithmetic and number formats */
int parse_fixed(char **p, long *out, int decimals);
void put_fixed(long v, int decimals);
void put_long(long v);
unsigned get16(char *p);
void put16(char *p, unsigned v);
long get32(char *p);
void put32(char *p, long v);
void mem_move(char *dst, char *src, int n);
void mem_set(char *dst, int c, int n);
int str_len(char *s);
int str_cat(char *buf, int n, char *s, int max);

/* EDITOR */
void editor(char *name);
int image_line(char *img, int n);  /* byte offset of line n (1-based) in an image */
void list_line(char *img, int n);

/* MCOM-10 / MCOM-20: monitor commands */
void mcom_speed(char *args);
void mcom_ldir(char *args);
void mcom_lset(char *args);
void mcom_limit(char *args, int upper);
void mcom_ldelete(char *args);
int loc_store(char *name, long *pose, char *cmd);
void mcom_fdir(char *args);
void mcom_fdel(char *args);
void mcom_initial(char *args);
void store_open(void);
void store_format(void);
int prog_find(char *name);
int prog_save(char *name, char *img, int bytes);
void prog_delete(int i);

/* MCOM-30 */
void servo_init(void);
void mcom_zero_return(char *args);
void mcom_here(char *args);
void mlib_fk(void);
void arm_joints(long *j);
void arm_pose(void);
extern int homed;

char *skip_spaces(char *s);
int at_end(char *s);
int ask_yes(char *question);
extern char line[];

#endif
