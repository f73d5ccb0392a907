/* editor.h -- EDITOR (Table 1): the program editor (editor.c). */
#ifndef EDITOR_H
#define EDITOR_H

void editor(char *name);
int image_line(char *img, int n);  /* byte offset of line n (1-based) in an image */
void list_line(char *img, int n);

#endif
