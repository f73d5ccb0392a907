/* runcom.h -- RUN-COM (the paper's Table 1): the executors of Table 2
 * (runcom.c; their prototypes generated from tokens.h into commands.h),
 * one record each, with the X_ codes of exec.h. */
#ifndef RUNCOM_H
#define RUNCOM_H

#include "commands.h"

int run_record(unsigned char *rec);   /* the record's executor: an X_ code */
void runcom_start(void);              /* a run begins: FOR / GOSUB stacks, outputs */
void runcom_grip(void);               /* the gripper valve OPEN/CLOSE set for the next move */
extern int for_sp;
extern int gosub_sp;

#endif
