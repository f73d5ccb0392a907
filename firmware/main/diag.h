/* diag.h -- DIAG (self-diagnosis, the paper's future work; docs/faults.md):
 * the main board's monitors, how a fault stops the arm, the fault log
 * (ELOG), the power-on self-test and DIAG. */
#ifndef DIAG_H
#define DIAG_H

/* A fault: code << 8 | part, the part 0 (none), an axis + 1 (1..4), or
 * PART_BANK + the EPROM bank (1, 2).  Codes: board.DIAG_FAULTS; the servo
 * board's DP_FAULT byte (code << 4 | axis + 1) is FAULT_OF_DP(byte). */
#define FAULT_OF_DP(b) (((b) >> 4 & 15) << 8 | ((b) & 15))
#define PART_BANK    0x10

extern int diag_fault;            /* the main board's own stopping finding (0: none) */
extern int post_ms;               /* the power-on self-test's run time, ms */

char *fault_text(int code);       /* what the console says of a fault code */
void diag_tick(void);             /* the 10 ms tick's monitors (an interrupt handler's) */
void diag_stop(int fault);        /* the arm stopped in hardware (the trip relay), the fault standing */
int diag_clear(void);             /* ZERO-RETURN: 0 when the standing finding is gone, else -1 (said) */
void diag_poll(void);             /* the warnings found since (battery, line noise): logged and said */
void diag_tell(int fault);        /* "J1: amplifier fault" onto the console */
void diag_said(int code);         /* a warning said (by the self-test): not again this power-on */

void elog_open(void);             /* at power-on: the log checked, this power-on counted */
void elog_add(int fault);         /* into the log: now, the program running and its line */
void mcom_elog(char *args);       /* ELOG [CLEAR] */

void post_run(void);              /* the power-on self-test, its report (diag_test.c) */
void mcom_diag(char *args);       /* DIAG: the self-test again, and with the arm homed, each axis driven */

#endif
