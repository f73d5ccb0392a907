/* mcom20.h -- MCOM-20 (Table 1): the CMOS store and its program directory
 * (mcom20.c; FDIR, FDEL, INITIAL). */
#ifndef MCOM20_H
#define MCOM20_H

void mcom_fdir(char *args);
void mcom_fdel(char *args);
void mcom_initial(char *args);
/* mcom20_store.c: the store, whole across power cuts (docs/store.md) */
void store_open(void);
void store_format(void);
int prog_find(char *name);
int prog_damaged(int i, char *what);  /* failed its checksum: said (for `what`), 1 */
int prog_save(char *name, char *img, int bytes);
void prog_delete(int i);
void st_begin(unsigned off, int n);   /* a change in place of n bytes at off begins (journaled) ... */
void st_end(void);                    /* ... and is done */
unsigned st_sum(char *p, unsigned n);
void store_sweep(void);
void image_sweep_labels(char *img);   /* free the labels no line carries and no record names */           /* free the names no stored program uses (and no location set) */
int loc_used(int i);              /* a stored program names location i (as of the last sweep) */

#endif
