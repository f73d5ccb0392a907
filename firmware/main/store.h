/* store.h -- the battery-backed store: programs, variables, locations,
 * limits, in the 32 KB CMOS RAM.  The board puts the CMOS RAM right above
 * the 32 KB of static RAM that holds the data segment, so the C code
 * reaches it with near pointers at DS:8000h (linear 10000h).  Offsets are
 * from the store's start; the host's tools/icode.py parses these defines.
 * 16-bit numbers in the store are little-endian (the 8086's own order);
 * inside intermediate-code records they are high byte first (the paper's). */
#ifndef STORE_H
#define STORE_H

#define NV_BASE      NV_OFFSET   /* DS offset of the CMOS RAM (board.h) */
#define NV_SIZE      0x8000

/* One corrupted byte costs at most the record it is in, and is said: every
 * record carries a check (a byte that makes the record's bytes add up to 0
 * mod 256, or a word that is its complement), and every mark that makes
 * power-on act (format, undo, move) is a word no single byte turns into
 * another valid one (docs/store.md). */
#define ST_MAGIC     0x0000   /* "SC86" and a layout version byte */
#define ST_VERSION   4        /* 4: the fault log at ST_LOG (a layout-3 store is moved up when its programs leave room) */
#define ST_FORMATTING 0x0006  /* FMT_MARK while INITIAL formats: a format cut short is finished at power-on */
#define FMT_MARK     0x464D   /* ("FM"; 0: not formatting; anything else: a damaged mark, ignored) */
#define ST_SPEED     0x0008   /* monitor speed, 1..100 % (low byte), its complement (high byte) */
#define ST_LIMITS    0x0010   /* 4 joints x (lower, upper: long, 0.01 deg or 0.01 mm; check word) */
#define LIM_SIZE     10
#define LIM_CHECK    8        /* st_sum of the 8 bytes before it, complemented */

#define ST_VARS      0x0040   /* the variable table */
#define NVARS        50
#define VAR_SIZE     10       /* name[6] (NUL padded; "" = free), value (int), set flag, check */
#define VAR_VALUE    6
#define VAR_SET      8
#define VAR_CHECK    9        /* the entry's bytes add up to 0 mod 256 */

#define ST_LOCS      0x0240   /* the location table */
#define NLOCS        50
#define LOC_SIZE     24       /* name[6], flags (bit 0 defined, bit 1 damaged), check, x y z r: long, 0.01 mm / 0.01 deg */
#define LOC_FLAGS    6
#define LOC_DAMAGED  2        /* its check failed at power-on: not defined, kept to be seen, LSET again */
#define LOC_CHECK    7        /* the entry's bytes add up to 0 mod 256 */
#define LOC_POSE     8

#define ST_DIR       0x0740   /* the program directory */
#define NPROGS       16
#define DIR_SIZE     16       /* name[6] ("" = free), lines, image offset, image bytes, image checksum, flags, check */
#define DIR_LINES    6
#define DIR_OFFSET   8
#define DIR_BYTES    10
#define DIR_SUM      12
#define DIR_FLAGS    14       /* bit 0: the image failed its checksum at power-on (1 byte) */
#define DIR_DAMAGED  1
#define DIR_CHECK    15       /* the entry's bytes add up to 0 mod 256 */
#define ST_DIRSUM    0x0840   /* the directory's checksum (16 bits) */

/* Power-cut safety (mcom20_store.c, docs/store.md).  The move record: an
 * image being moved down to close a gap, finished at power-on if cut. */
#define ST_MOVE      0x0842
#define MV_SLOT      0        /* directory slot + 1 (0: no move under way; written last) */
#define MV_SRC       2
#define MV_DST       4
#define MV_LEN       6
#define MV_DONE      8        /* bytes copied so far */
#define MV_CHECK     10       /* st_sum of slot, source, destination, length, complemented (0 with no move) */
/* The undo journal: the old bytes of a change in place, put back at
 * power-on if the change was cut short. */
#define ST_UNDO      0x0850
#define UNDO_VALID   0        /* UNDO_MARK: the copy below is whole and the change not finished (a word) */
#define UNDO_MARK    0x4A55   /* ("UJ"; 0: none; anything else: a damaged mark, ignored) */
#define UNDO_ADDR    2
#define UNDO_LEN     4
#define UNDO_SUM     6        /* st_sum of the address, length and old bytes, complemented */
#define UNDO_DATA    8
#define UNDO_MAX     272      /* the directory and its checksum (258) fit */

#define ST_HEAP      0x0970   /* program images, packed from here */
#define ST_END       0x7E00   /* ... to here; a layout-3 store kept as it is (its programs reach */
#define ST_END3      0x8000   /*  where the log goes) to here: HEAP_END (lang.h) */

/* The fault log (diag.c, docs/faults.md): a header, then ELOG_N entries in
 * a ring, the oldest overwritten.  Each entry has its own check byte (a
 * free, all-zero one is whole), the header too; an entry is written whole
 * before the header counts it. */
#define ST_LOG       0x7E00
#define ELOG_NEXT    0        /* the entry the next fault goes into, 0..ELOG_N-1 */
#define ELOG_COUNT   1        /* entries held, 0..ELOG_N */
#define ELOG_BOOTS   2        /* power-ons since the log began (16 bits) */
#define ELOG_HCHECK  15       /* the header's 16 bytes add up to 0 mod 256 */
#define ELOG_HEAD    16
#define ELOG_N       31
#define ELOG_SIZE    16       /* time, code, axis, program, line, power-on, check */
#define EL_TIME      0        /* 10 ms ticks since that power-on (32 bits) */
#define EL_CODE      4        /* board.DIAG_FAULTS' code (0: free) */
#define EL_AXIS      5        /* 0: none, else the axis + 1 */
#define EL_PROG      6        /* the program running (NUL padded; "" none) */
#define EL_LINE      12       /* its line (16 bits) */
#define EL_BOOT      14       /* the low byte of ELOG_BOOTS when it happened */
#define EL_CHECK     15       /* the entry's bytes add up to 0 mod 256 */

/* A program image: [lines: 2][the label table: NLABELS x 2 (label numbers,
 * FFFFh = free)], then per line [source length: 1][source][the record]. */
#define NLABELS      50
#define IMG_LABELS   2
#define IMG_LINES    (2 + 2 * NLABELS)
#define LABEL_FREE   0xFFFFu

#define NAME_MAX     5

#endif
