/* MCOM-20 -- monitor-mode command execution and data initialisation (the
 * paper's Table 1): the CMOS store's format, its program directory, and
 * INITIAL. */
#include "board.h"
#include "arm.h"
#include "io.h"
#include "conio.h"
#include "lang.h"

char *store = (char *)NV_BASE;

/* Default soft limits: the arm's mechanical ranges (arm.h, from
 * sim/params.py), lower and upper per axis, 0.01 units. */
static long default_limits[8] = ARM_LIMITS;

static int magic_ok()
{
    return store[0] == 'S' && store[1] == 'C' && store[2] == '8' && store[3] == '6' &&
           store[4] == ST_VERSION;
}

void store_format()
{
    int i;
    mem_set(store, 0, ST_HEAP);
    for (i = 0; i < 8; i++)
        put32(ST(ST_LIMITS + 4 * i), default_limits[i]);
    store[ST_SPEED] = 100;
    store[0] = 'S';
    store[1] = 'C';
    store[2] = '8';
    store[3] = '6';
    store[4] = ST_VERSION;
}

/* At power-on: keep what the battery kept, or start a fresh store. */
void store_open()
{
    if (!magic_ok()) {
        store_format();
        con_puts("CMOS store: blank, formatted\n");
        return;
    }
    con_puts("CMOS store: kept, ");
    {
        int i, n = 0;
        for (i = 0; i < NPROGS; i++)
            if (DIRENT(i)[0])
                n++;
        con_putdec(n);
    }
    con_puts(" programs\n");
    store_sweep();
}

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

void store_sweep()
{
    int i;
    mem_set(used_var, 0, NVARS);
    mem_set(used_loc, 0, NLOCS);
    for (i = 0; i < NPROGS; i++)
        if (DIRENT(i)[0])
            mark_image(ST(get16(DIRENT(i) + DIR_OFFSET)));
    for (i = 0; i < NVARS; i++)
        if (VAR(i)[0] && !used_var[i])
            mem_set(VAR(i), 0, VAR_SIZE);
    for (i = 0; i < NLOCS; i++)
        if (LOC(i)[0] && !used_loc[i] && !loc_defined(i))
            mem_set(LOC(i), 0, LOC_SIZE);
}

int prog_find(name)
char *name;
{
    int i;
    for (i = 0; i < NPROGS; i++)
        if (DIRENT(i)[0] && str_eq(DIRENT(i), name))
            return i;
    return -1;
}

static unsigned heap_end()
{
    int i;
    unsigned end = ST_HEAP, e;
    for (i = 0; i < NPROGS; i++)
        if (DIRENT(i)[0]) {
            e = get16(DIRENT(i) + DIR_OFFSET) + get16(DIRENT(i) + DIR_BYTES);
            if (e > end)
                end = e;
        }
    return end;
}

/* Remove program i and close the gap behind it. */
void prog_delete(i)
int i;
{
    unsigned off = get16(DIRENT(i) + DIR_OFFSET);
    unsigned bytes = get16(DIRENT(i) + DIR_BYTES);
    unsigned end = heap_end();
    int k;
    mem_move(ST(off), ST(off + bytes), end - off - bytes);
    mem_set(DIRENT(i), 0, DIR_SIZE);
    for (k = 0; k < NPROGS; k++)
        if (DIRENT(k)[0] && get16(DIRENT(k) + DIR_OFFSET) > off)
            put16(DIRENT(k) + DIR_OFFSET, get16(DIRENT(k) + DIR_OFFSET) - bytes);
}

/* Save an image under `name`; the old version goes only once the new one
 * is sure to fit.  0, or -1 with the reason printed. */
int prog_save(name, img, bytes)
char *name;
char *img;
int bytes;
{
    int i = prog_find(name), k;
    unsigned room = ST_END - heap_end();
    if (i >= 0)
        room += get16(DIRENT(i) + DIR_BYTES);
    if ((unsigned)bytes > room) {
        con_puts("? the CMOS store is full: ");
        con_putdec(room);
        con_puts(" bytes free, ");
        con_putdec(bytes);
        con_puts(" needed; nothing saved\n");
        return -1;
    }
    if (i < 0) {
        for (k = 0; k < NPROGS; k++)
            if (!DIRENT(k)[0])
                break;
        if (k == NPROGS) {
            con_puts("? the program directory is full (16); nothing saved\n");
            return -1;
        }
    } else {
        prog_delete(i);
        k = i;
    }
    i = heap_end();
    mem_move(ST(i), img, bytes);
    mem_set(DIRENT(k), 0, DIR_SIZE);
    mem_move(DIRENT(k), name, NAME_MAX + 1);
    put16(DIRENT(k) + DIR_LINES, get16(img));
    put16(DIRENT(k) + DIR_OFFSET, i);
    put16(DIRENT(k) + DIR_BYTES, bytes);
    return 0;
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
