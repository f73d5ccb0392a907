/* main.h -- MAIN (the paper's Table 1): the monitor's line reader and
 * command dispatch (main.c); what the other modules borrow from it. */
#ifndef MAIN_H
#define MAIN_H

char *skip_spaces(char *s);
int at_end(char *s);
int ask_yes(char *question);  /* Y: 1, anything else: 0 */
extern char line[];           /* the monitor's input line */

#endif
