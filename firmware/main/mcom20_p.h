/* mcom20_p.h -- inside MCOM-20: what its store (mcom20_store.c) shares
 * with its power-on check (mcom20_boot.c). */
#ifndef MCOM20_P_H
#define MCOM20_P_H

#define DIRJ (NPROGS * DIR_SIZE + 2)        /* the directory and its checksum, journaled together */

extern long default_limits[8];              /* each axis' mechanical range (ARM_LIMITS) */
unsigned lim_check(int a);                  /* axis a's soft limits' check word, as it should be */
unsigned undo_check(void);                  /* the undo journal's check word, as it should be */
unsigned dir_sum(void);                     /* the directory's checksum, as it should be */
void dir_seal(void);                        /* every entry's check and the checksum made right */
void put_mark(void);                        /* "SC86", the layout, the formatting mark cleared */
unsigned move_check(unsigned slot);         /* the move record's check word, as it should be */
void move_finish(void);                     /* the move under way, to its end */
unsigned heap_end(void);                    /* where the packed program images end */

#endif
