/* servo.h -- the main board's side of the link to the servo board. */
#ifndef SERVO_H
#define SERVO_H

int servo_ping(int token);
void servo_report(void);
void servo_tick(void);
void seg_push(long *step256, int *ff, int len);
void seg_flush(void);
int seg_idle(void);
int seg_wait(void);
extern int seg_stalled;
extern int servo_ok;              /* the servo board answered at power-on */


#endif
