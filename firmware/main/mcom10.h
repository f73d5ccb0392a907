/* mcom10.h -- MCOM-10 (Table 1): the monitor's SPEED, location and limit
 * commands (mcom10.c). */
#ifndef MCOM10_H
#define MCOM10_H

void mcom_speed(char *args);
void mcom_ldir(char *args);
void mcom_lset(char *args);
void mcom_limit(char *args, int upper);
void mcom_ldelete(char *args);
void loc_unset(int i);
int loc_store(char *name, long *pose, char *cmd);   /* 0, or -1 with the message told */

#endif
