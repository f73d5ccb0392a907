/* MCOM-30's state that the rest of the firmware reads too: ZERO-RETURN's
 * "homed" and each axis' home edge (DIAG watches the home switches by
 * them), the VPNT points waiting, each axis' name.  MCOM-30's code lies
 * in bank 2 (the board's revision B: firmware/Makefile), and bank 1 links
 * without bank 2's data; so what both read is defined here, in bank 1, and
 * both links see the one copy (tools/banks.py refuses bank-2 data that
 * bank 1 reads). */
#include "board.h"
#include "arm.h"
#include "mcom30.h"

int homed;                     /* ZERO-RETURN done: joint zeros known (mcom30_home.c) */
long home_count[NAXES];        /* each axis' encoder position at its home edge (mcom30_home.c) */
int via_n;                     /* VPNT points waiting for MOVEP (mcom30_move.c) */
char *axis_names[NAXES] = AXIS_NAMES;
