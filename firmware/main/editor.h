/* editor.h -- EDITOR (Table 1): the program editor (editor.c). */
#ifndef EDITOR_H
#define EDITOR_H

void editor(char *name);
int image_line(char *img, int n);  /* byte offset of line n (1-based) in an image */
void list_line(char *img, int n);
/* for TEACH (mcom30_teach.c): the program being taught sits in the editor's buffer */
int edit_open(char *name);        /* 1 stored, 0 new, -1 damaged (said) */
int edit_save(void);              /* as E: 0, or -1 (told) */
void edit_to_end(void);
void edit_drop_last(void);
int edit_teach(char *name, char *cmd, char *who);   /* the pose into name, "cmd name" at the cursor */

#endif
