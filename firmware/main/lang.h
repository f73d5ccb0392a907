/* lang.h -- what the language's modules share: the store's tables (in the
 * CMOS RAM, see store.h) and the editor's program buffer; and, for their
 * users, every Table-1 module's header. */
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
#define HEAP_END     (store[4] == 3 ? ST_END3 : ST_END)   /* (store.h: a layout-3 store has no log) */
#define VAR(i)       ST(ST_VARS + (i) * VAR_SIZE)
#define LOC(i)       ST(ST_LOCS + (i) * LOC_SIZE)
#define DIRENT(i)    ST(ST_DIR + (i) * DIR_SIZE)
#define LIM(a)       ST(ST_LIMITS + (a) * LIM_SIZE)     /* axis a's soft limits: lower, upper (long) */
/* A record's check made again after it changed (mcom20_store.c). */
#define VAR_SEAL(i)  st_seal(VAR(i), VAR_SIZE, VAR_CHECK)
#define LOC_SEAL(i)  st_seal(LOC(i), LOC_SIZE, LOC_CHECK)

/* The program in the editor: a store image (store.h), EDIT_MAX bytes. */
extern char edit_buf[];
extern char edit_name[];
extern int edit_used;        /* bytes of edit_buf in use */

/* Each Table-1 module's functions, in its own header. */
#include "main.h"
#include "editor.h"
#include "intercom.h"
#include "mcom10.h"
#include "mcom20.h"
#include "mcom30.h"
#include "mlib.h"

#endif
