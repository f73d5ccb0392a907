/* MCOM-20 -- monitor-mode command execution and data initialisation (the
 * paper's Table 1): the name tables' housekeeping and INITIAL.  The
 * store itself -- its format, the program directory, power-cut safety --
 * is mcom20_store.c, and its check at power-on mcom20_boot.c. */
#include "board.h"
#include "arm.h"
#include "io.h"
#include "conio.h"
#include "lang.h"

char *store = (char *)NV_BASE;

/* ---- the name tables' housekeeping ---------------------------------------
 * A name stays in the variable or location table while a stored program
 * uses it (records refer to names by their index) or, for a location,
 * while it is set.  store_sweep() frees the rest: run after E, Q, FDEL and
 * LDELETE, so names of deleted or discarded lines and LDELETEd locations
 * do not fill the tables up. */
struct operands {
    int token;
    char *kinds;              /* tokens.h's operand layout, one letter each (commands.h) */
};
static struct operands operands[] = {
    OPERAND_TABLE
};
static char used_var[NVARS], used_loc[NLOCS], used_lab[NLABELS];
static unsigned var_base = VAR_BASE;  /* (bcc mis-folds `v - 65486u` with the constant: exec.c) */

static void mark_val(p)
unsigned char *p;
{
    unsigned v = (unsigned)p[0] << 8 | p[1];
    if (v >= var_base && v - var_base < NVARS)
        used_var[v - var_base] = 1;
}

static void mark_record(r)
unsigned char *r;
{
    unsigned char *p = r + 3, *end = r + r[0] - 1;
    char *k = "";
    int i;
    for (i = 0; operands[i].kinds; i++)
        if (operands[i].token == r[1])
            k = operands[i].kinds;
    for (; *k && p < end; k++) {
        switch (*k) {
        case 'v': mark_val(p); p += 2; break;
        case 's': mark_val(p + 1); p += 3; break;
        case 'V': if (*p < NVARS) used_var[*p] = 1; p++; break;
        case 'L': if (*p < NLOCS) used_loc[*p] = 1; p++; break;
        case 'l': if (*p < NLABELS) used_lab[*p] = 1; p++; break;
        default: p++;
        }
    }
}

/* 1 if a stored program names location i. */
int loc_used(i)
int i;
{
    return i >= 0 && i < NLOCS && used_loc[i];
}

/* Mark what every record of a program image names (and its lines' labels). */
static void mark_image(img)
char *img;
{
    int n, lines = get16(img);
    unsigned off = IMG_LINES;
    for (n = 0; n < lines; n++) {
        unsigned char *r = (unsigned char *)img + off + 1 + (unsigned char)img[off];
        mark_record(r);
        if (r[2] < NLABELS)
            used_lab[r[2]] = 1;
        off += 1 + (unsigned char)img[off] + r[0];
    }
}

/* A program image's labels that no line carries and no record names are
 * freed (a labelled line deleted in the editor left its label behind). */
void image_sweep_labels(img)
char *img;
{
    int i;
    mem_set(used_lab, 0, NLABELS);
    mark_image(img);
    for (i = 0; i < NLABELS; i++)
        if (!used_lab[i])
            put16(img + IMG_LABELS + 2 * i, LABEL_FREE);
}

/* A label the records of a program image jump to and none of its lines
 * carries (GOTO 99, no line 99): its number, or -1.  (After a sweep: the
 * names it marks are the stored program's, marked already.) */
int image_lost_label(img)
char *img;
{
    int n, lines = get16(img);
    unsigned off;
    unsigned char *r;
    mem_set(used_lab, 0, NLABELS);
    for (n = 0, off = IMG_LINES; n < lines; n++, off += 1 + (unsigned char)img[off] + r[0])
        mark_record(r = (unsigned char *)img + off + 1 + (unsigned char)img[off]);
    for (n = 0, off = IMG_LINES; n < lines; n++, off += 1 + (unsigned char)img[off] + r[0])
        if ((r = (unsigned char *)img + off + 1 + (unsigned char)img[off])[2] < NLABELS)
            used_lab[r[2]] = 0;
    for (n = 0; n < NLABELS; n++)
        if (used_lab[n])
            return get16(img + IMG_LABELS + 2 * n);
    return -1;
}

/* A table entry freed (journaled: a power cut leaves it whole, named or
 * free, never half cleared -- which its check would call damaged). */
static void free_entry(off, n)
unsigned off;
int n;
{
    st_begin(off, n);
    mem_set(ST(off), 0, n);
    st_end();
}

void store_sweep()
{
    int i;
    mem_set(used_var, 0, NVARS);
    mem_set(used_loc, 0, NLOCS);
    for (i = 0; i < NPROGS; i++)
        if (DIRENT(i)[0])
            mark_image(ST(get16(DIRENT(i) + DIR_OFFSET)));
    for (i = 0; i < NVARS; i++)
        if (VAR(i)[0] && !used_var[i] && !VAR(i)[VAR_SET])     /* (a value is kept, as a set location is) */
            free_entry(ST_VARS + i * VAR_SIZE, VAR_SIZE);
    for (i = 0; i < NLOCS; i++)
        if (LOC(i)[0] && !used_loc[i] && !loc_defined(i) && !loc_damaged(i))   /* (a damaged one stays to be seen) */
            free_entry(ST_LOCS + i * LOC_SIZE, LOC_SIZE);
}

int ask_yes(question)
char *question;
{
    char *p;
    con_puts(question);
    con_getline(line, LINE_MAX);
    p = skip_spaces(line);
    return (*p == 'Y' || *p == 'y') && at_end(p + 1);
}

void mcom_initial(args)
char *args;
{
    if (!at_end(args)) {
        con_puts("? INITIAL takes no arguments\n");
        return;
    }
    if (!ask_yes("INITIAL: erase all programs, locations and variables? (Y/N) ")) {
        con_puts("INITIAL cancelled: nothing erased\n");
        return;
    }
    store_format();
    con_puts("INITIAL: store erased, default limits restored\n");
}
