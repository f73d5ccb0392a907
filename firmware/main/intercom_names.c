/* INTER-COM: the variable and location tables (in the CMOS store) and a
 * program's labels: look a name up, or note a new one for inter_commit. */
#include "board.h"
#include "io.h"
#include "conio.h"
#include "lang.h"
#include "intercom_p.h"

/* ---- the tables: look up, or note a new name ---------------------------- */
/* The variable and location tables, and the names a line would add. */

struct names ic_vars = {ST_VARS, NVARS, VAR_SIZE, VAR_CHECK, "the variable table is full (50): "};
struct names ic_locs = {ST_LOCS, NLOCS, LOC_SIZE, LOC_CHECK, "the location table is full (50): "};

#define ENTRY(t, i) ST((t)->base + (i) * (t)->size)

static int table_find(t, name)
struct names *t;
char *name;
{
    int i;
    for (i = 0; i < t->count; i++)
        if (ENTRY(t, i)[0] && str_eq(ENTRY(t, i), name))
            return i;
    return -1;
}

int var_find(name)
char *name;
{
    return table_find(&ic_vars, name);
}

int loc_find(name)
char *name;
{
    return table_find(&ic_locs, name);
}

int loc_defined(i)
int i;
{
    return LOC(i)[LOC_FLAGS] & 1;
}

int loc_damaged(i)
int i;
{
    return LOC(i)[LOC_FLAGS] & LOC_DAMAGED;
}

static int slot_pending(idx, list, n)
int idx;
int *list;
int n;
{
    int k;
    for (k = 0; k < n; k++)
        if (list[k] == idx)
            return 1;
    return 0;
}

static int copy_name(dst, s)
char *dst;
char *s;
{
    int i;
    for (i = 0; i <= NAME_MAX; i++)
        dst[i] = i < NAME_MAX && *s ? *s++ : 0;
    return 0;
}

/* The index `name` has, or will have once the line is stored. */
int name_ref(t, name, col)
struct names *t;
char *name;
int col;
{
    int i, k;
    i = table_find(t, name);
    if (i >= 0)
        return i;
    for (k = 0; k < t->n; k++)
        if (str_eq(t->pend[k], name))
            return t->idx[k];
    for (i = 0; i < t->count; i++)
        if (!ENTRY(t, i)[0] && !slot_pending(i, t->idx, t->n))
            break;
    if (i == t->count || t->n == PEND)
        return fail_word(col, t->full, name);
    copy_name(t->pend[t->n], name);
    t->idx[t->n++] = i;
    return i;
}

/* Register the noted names: fresh entries, the name first. */
void name_commit(t)
struct names *t;
{
    int k;
    char *e;
    for (k = 0; k < t->n; k++) {
        e = ENTRY(t, t->idx[k]);
        mem_set(e, 0, t->size);            /* a variable's value is NULL, a location unset */
        copy_name(e, t->pend[k]);
        st_seal(e, t->size, t->check);
    }
}


int label_ref(n, col)
unsigned n;
int col;
{
    int i, k;
    for (i = 0; i < NLABELS; i++)
        if (get16(LABELS + 2 * i) == n)
            return i;
    for (k = 0; k < ic_npend_lab; k++)
        if (ic_pend_lab[k] == n)
            return ic_pend_lab_idx[k];
    for (i = 0; i < NLABELS; i++)
        if (get16(LABELS + 2 * i) == LABEL_FREE && !slot_pending(i, ic_pend_lab_idx, ic_npend_lab))
            break;
    if (i == NLABELS || ic_npend_lab == PEND)
        return fail(col, "the label table is full (50 labels)");
    ic_pend_lab[ic_npend_lab] = n;
    ic_pend_lab_idx[ic_npend_lab++] = i;
    return i;
}

/* The line number of the line whose record carries label index idx, or 0. */
int label_line(idx)
int idx;
{
    int n, lines = get16(edit_buf);
    char *p;
    for (n = 1; n <= lines; n++) {
        p = edit_buf + image_line(edit_buf, n);
        if ((unsigned char)p[1 + (unsigned char)p[0] + 2] == idx)
            return n;
    }
    return 0;
}

