/* exec.h -- execution mode: EXEC walks the intermediate code, RUN-COM's
 * executors (Table 2: cls_ser ... vpt_ser) carry out one record each. */
#ifndef EXEC_H
#define EXEC_H

#define MAX_LINES   300
#define FOR_DEPTH   8
#define GOSUB_DEPTH 8

/* What an executor tells EXEC. */
#define X_NEXT   0        /* go on with the next line */
#define X_JUMP   1        /* go on at exec_target */
#define X_STOP   2        /* STOP: the run ends */
#define X_ERROR  3        /* a runtime error, exec_error says which */
#define X_ABORT  4        /* the operator aborted (Ctrl-C / ESC) */

extern int exec_line;           /* the line running (1-based) */
extern int exec_running;        /* a RUN under way (exec_prog, exec_line: where) */
extern char exec_prog[];        /* its program's name */
extern int exec_target;         /* where X_JUMP goes */
extern char *exec_error;
extern char exec_errbuf[];       /* 80 bytes */
extern unsigned char *exec_rec;  /* the record running */
extern int prog_speed;          /* SPEED n in the program, % */
extern int exec_lines;          /* the running program's line count */
char *exec_image(void);         /* its store image */

void mcom_run(char *args);

/* shared by the executors */
int x_val(unsigned char *p, unsigned *out);     /* a val operand's value, or -1 */
int x_label_line(int idx);                       /* line of a label index, or 0 */
int x_fail(char *msg);
int x_fail_name(char *msg, char *name);
int x_wait_ticks(unsigned ticks);                /* DELAY: X_NEXT, or X_ABORT */
int x_wait_return(void);                         /* PAUSE / step: X_NEXT, or X_ABORT */
int x_abort_key(void);                           /* Ctrl-C or ESC typed */

#include "runcom.h"

#endif
