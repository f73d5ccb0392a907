/* mcom20.h -- MCOM-20 (Table 1): the CMOS store and its program directory
 * (mcom20.c; FDIR, FDEL, INITIAL). */
#ifndef MCOM20_H
#define MCOM20_H

void mcom_fdir(char *args);
void mcom_fdel(char *args);
void mcom_initial(char *args);
/* mcom20_store.c: the store, whole across power cuts (docs/store.md) */
void store_open(void);                /* (mcom20_boot.c: at power-on) */
extern int store_lost;                /* ... found its mark gone: what it held is lost */
void store_format(void);
int prog_find(char *name);
int prog_damaged(int i, char *what);  /* failed its checksum: said (for `what`), 1 */
int prog_save(char *name, char *img, int bytes);
void prog_delete(int i);
void st_begin(unsigned off, int n);   /* a change in place of n bytes at off begins (journaled) ... */
void st_end(void);                    /* ... and is done */
unsigned st_sum(char *p, unsigned n);
void st_word(unsigned off, unsigned v);       /* a word of the store, in one instruction */
void st_seal(char *p, int n, int at);         /* p[at]: the n bytes at p add up to 0 mod 256 */
int st_whole(char *p, int n);                 /* ... and do they? */
void lim_seal(int a);                         /* axis a's soft limits' check word */
void speed_set(int v);                        /* SPEED and its complement, in one word */
void store_sweep(void);               /* free the names no stored program uses (and no value or location set) */
void image_sweep_labels(char *img);   /* free the labels no line carries and no record names */
int image_lost_label(char *img);      /* a label jumped to that no line carries, or -1 */
int loc_used(int i);              /* a stored program names location i (as of the last sweep) */

#endif
