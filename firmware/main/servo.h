/* servo.h -- the main board's side of the link to the servo board. */
#ifndef SERVO_H
#define SERVO_H

int servo_ping(int token);
void servo_report(void);

#endif
