/* MCOM-20, part 3: the CMOS store at power-on (docs/store.md): what a
 * power cut interrupted is undone or finished, what a bad byte damaged is
 * said by name and set aside -- never more than the record it is in --,
 * and what is whole is kept. */
#include "board.h"
#include "arm.h"
#include "io.h"
#include "conio.h"
#include "lang.h"
#include "mcom20_p.h"

#define SPEED_DAMAGED 10       /* a SPEED whose check failed: slow, until the operator sets one */

int store_lost;                /* its mark gone at power-on: the contents lost (the fault log says so) */

/* The mark: "SC86" and this layout (or layout 3, kept where its programs
 * left no room for the fault log: upgrade()). */
static int magic_ok()
{
    return store[0] == 'S' && store[1] == 'C' && store[2] == '8' && store[3] == '6' &&
           (store[4] == ST_VERSION || store[4] == 3);
}

static int blank()
{
    int i;
    for (i = 0; i < ST_HEAP; i++)
        if (store[i])
            return 0;
    return 1;
}

/* A change the power cut short: undone, or (a move, a format) finished.
 * A mark that is neither "none" nor its one valid word, or a record that
 * fails its check, is damage, not a cut: said, and nothing done with it. */
static void recover()
{
    unsigned mark = get16(ST(ST_FORMATTING)), n, off, slot;
    if (mark == FMT_MARK) {
        store_format();
        con_puts("CMOS store: INITIAL had been cut short by a power cut: finished\n");
        return;
    }
    if (mark) {
        st_word(ST_FORMATTING, 0);
        con_puts("CMOS store: the formatting mark is damaged: ignored (nothing formatted)\n");
    }
    mark = get16(ST(ST_UNDO + UNDO_VALID));
    n = get16(ST(ST_UNDO + UNDO_LEN));
    off = get16(ST(ST_UNDO + UNDO_ADDR));
    if (mark == UNDO_MARK && n <= UNDO_MAX && off < ST_HEAP && off + n <= ST_HEAP &&
        get16(ST(ST_UNDO + UNDO_SUM)) == undo_check()) {
        mem_move(ST(off), ST(ST_UNDO + UNDO_DATA), n);
        con_puts("CMOS store: a change had been cut short by a power cut: undone\n");
    } else if (mark)
        con_puts("CMOS store: the undo journal is damaged: ignored (nothing undone)\n");
    if (mark)
        st_end();
    slot = get16(ST(ST_MOVE + MV_SLOT));
    if (slot && slot <= NPROGS && get16(ST(ST_MOVE + MV_CHECK)) == move_check(slot) &&
        get16(ST(ST_MOVE + MV_DST)) < get16(ST(ST_MOVE + MV_SRC)) &&
        get16(ST(ST_MOVE + MV_DONE)) <= get16(ST(ST_MOVE + MV_LEN))) {
        move_finish();
        con_puts("CMOS store: a program being moved when the power went: moved\n");
    } else if (slot) {
        st_word(ST_MOVE + MV_SLOT, 0);
        mem_set(ST(ST_MOVE + MV_SRC), 0, MV_CHECK + 2 - MV_SRC);
        con_puts("CMOS store: the move record is damaged: ignored (nothing moved)\n");
    }
}

static int name_ok(d)
char *d;
{
    int n = 0;
    while (n < NAME_MAX && is_letter(d[n]))
        n++;
    return n > 0 && !d[n];
}

/* Directory entry i whole: its name, its image inside the heap and not
 * overlapping an earlier whole one's (`drop`: the entries found broken). */
static int entry_ok(i, drop)
int i;
char *drop;
{
    char *d = DIRENT(i);
    unsigned off = get16(d + DIR_OFFSET), n = get16(d + DIR_BYTES), o2;
    int k;
    if (!name_ok(d) || off < ST_HEAP || n < IMG_LINES || n > EDIT_MAX || n > HEAP_END - off ||
        get16(ST(off)) != get16(d + DIR_LINES))
        return 0;
    for (k = 0; k < i; k++)
        if (DIRENT(k)[0] && drop[k] != 1) {
            o2 = get16(DIRENT(k) + DIR_OFFSET);
            if (off < o2 + get16(DIRENT(k) + DIR_BYTES) && o2 < off + n)
                return 0;
        }
    return 1;
}

/* Entry i of a table of `count` entries of `size` bytes names another
 * entry's name: two entries never share one in a whole store, so a damaged
 * entry that does got its name from a corrupted byte; saying it, or keeping
 * it under that name, would blame (and shadow) the intact one. */
static int name_twin(base, count, size, i)
unsigned base;
int count;
int size;
int i;
{
    char *e = ST(base + i * size);
    int k;
    for (k = 0; k < count; k++)
        if (k != i && str_eq(ST(base + k * size), e))
            return 1;
    return 0;
}

/* The name by which a damaged entry is said: its own if it is whole and
 * no other's. */
static char *said_as(base, count, size, i)
unsigned base;
int count;
int size;
int i;
{
    char *e = ST(base + i * size);
    if (name_ok(e) && !name_twin(base, count, size, i))
        return e;
    return e[0] || e[1] ? "(a garbled name)" : "(a free one)";
}

static void told(what, name, why)
char *what;
char *name;
char *why;
{
    con_puts("CMOS store: ");
    con_puts(what);
    if (name) {
        con_puts(" ");
        con_puts(name);
    }
    con_puts(why);
    con_puts("\n");
}

/* The entries of a variable or location table that fail their check: said
 * by name (if the name is whole enough to say), the value taken away (a
 * variable NULL, a location undefined and marked damaged, its pose kept to
 * be seen), or a free entry cleared. */
static void check_table(base, count, size, at, what, why)
unsigned base;
int count;
int size;
int at;
char *what;
char *why;
{
    int i;
    char *e;
    for (i = 0; i < count; i++) {
        e = ST(base + i * size);
        if (st_whole(e, size))
            continue;
        told(what, said_as(base, count, size, i), why);
        st_begin(base + i * size, size);
        if (!name_ok(e) || name_twin(base, count, size, i))
            mem_set(e, 0, size);
        else if (base == ST_VARS) {
            put16(e + VAR_VALUE, 0);
            e[VAR_SET] = 0;
        } else
            e[LOC_FLAGS] = LOC_DAMAGED;
        st_seal(e, size, at);
        st_end();
    }
}

/* What is damaged, said and set aside; what is whole, kept; values out of
 * range put back to their defaults.  The store is written only when
 * something must change (journaled, as every change). */
static void check()
{
    char what[NPROGS];                  /* per entry: 0 whole, 1 to drop, 2 damaged */
    int i, a, change = get16(ST(ST_DIRSUM)) != dir_sum();
    char *d;
    long lo, hi;
    if (change)
        told("the directory's checksum is wrong;", 0, " each entry checked");
    for (i = 0; i < NPROGS; i++) {
        d = DIRENT(i);
        what[i] = 0;
        if (!st_whole(d, DIR_SIZE)) {
            what[i] = 1;                /* (its own check: no neighbour is judged by it) */
            change = 1;
            told("directory entry", said_as(ST_DIR, NPROGS, DIR_SIZE, i), " is damaged (its check): dropped");
            continue;
        }
        if (!d[0])
            continue;
        if (!entry_ok(i, what)) {
            what[i] = 1;
            told("directory entry", said_as(ST_DIR, NPROGS, DIR_SIZE, i), " is damaged: dropped");
        } else if (st_sum(ST(get16(d + DIR_OFFSET)), get16(d + DIR_BYTES)) != get16(d + DIR_SUM)) {
            what[i] = 2;
            told("program", d, " is damaged (its checksum): EDIT and RUN refuse it; FDEL it");
        }
        if (what[i] == 1 || (what[i] == 2 && !(d[DIR_FLAGS] & DIR_DAMAGED)))
            change = 1;
    }
    if (change) {
        st_begin(ST_DIR, DIRJ);
        for (i = 0; i < NPROGS; i++)
            if (what[i] == 1)
                mem_set(DIRENT(i), 0, DIR_SIZE);
            else if (what[i] == 2)
                DIRENT(i)[DIR_FLAGS] |= DIR_DAMAGED;
        dir_seal();
        st_end();
    }
    a = (unsigned char)store[ST_SPEED];
    if ((unsigned char)store[ST_SPEED + 1] != (unsigned char)~a) {
        speed_set(SPEED_DAMAGED);
        told("SPEED is damaged (its check):", 0, " 10 % until SPEED sets it");
    } else if (!a || a > 100) {
        speed_set(100);
        told("SPEED was out of range:", 0, " 100 again");
    }
    for (a = 0; a < 4; a++) {
        lo = get32(LIM(a));
        hi = get32(LIM(a) + 4);
        i = get16(LIM(a) + LIM_CHECK) != lim_check(a);
        if (i || lo >= hi || lo < default_limits[2 * a] || hi > default_limits[2 * a + 1]) {
            st_begin(ST_LIMITS + a * LIM_SIZE, LIM_SIZE);
            put32(LIM(a), default_limits[2 * a]);
            put32(LIM(a) + 4, default_limits[2 * a + 1]);
            lim_seal(a);
            st_end();
            told("the soft limits of", axis_names[a], i ? " are damaged (their check): the mechanical range again"
                                                         : " were out of range: the mechanical range again");
        }
    }
    for (i = 0; i < NLOCS; i++)
        if (st_whole(LOC(i), LOC_SIZE) && (LOC(i)[LOC_FLAGS] & LOC_DAMAGED))
            told("location", LOC(i), " is still damaged: refused for motion until LSET again");
    check_table(ST_VARS, NVARS, VAR_SIZE, VAR_CHECK, "variable", " is damaged (its check): no value until set");
    check_table(ST_LOCS, NLOCS, LOC_SIZE, LOC_CHECK, "location",
                " is damaged (its check): refused for motion until LSET again");
}

/* At power-on: keep what the battery kept, finish or undo what a power
 * cut interrupted, say what is damaged; format only a blank store, or
 * one the operator agrees to lose. */
/* A store of layout 3 (no fault log) whose programs leave the log's place
 * free: moved up to layout 4 -- the log's bytes zeroed (an empty, whole
 * log), then the version byte, one write: a cut leaves either layout. */
static void upgrade()
{
    int i;
    if (!(store[0] == 'S' && store[1] == 'C' && store[2] == '8' && store[3] == '6' && store[4] == 3))
        return;
    if (heap_end() > ST_LOG) {
        con_puts("CMOS store: layout 3 kept as it is, without a fault log: its programs reach where the "
                 "log goes (FDEL one to make room)\n");
        return;
    }
    for (i = ST_LOG; i < NV_SIZE; i++)
        store[i] = 0;
    store[4] = ST_VERSION;
    con_puts("CMOS store: moved up to layout 4 (a fault log beside the programs); nothing lost\n");
}

void store_open()
{
    int i, right, n = 0;
    upgrade();
    if (!magic_ok()) {
        if (blank()) {
            store_format();
            mem_set(ST(ST_LOG), 0, NV_SIZE - ST_LOG);     /* (the log too: nothing of it was kept) */
            con_puts("CMOS store: blank, formatted\n");
            return;
        }
        /* (a mark more than one byte off is a store that lost its contents --
         * random bytes match two of four by chance once in ~10,000; one byte
         * off is damage to the mark alone, what it marks may well be whole) */
        right = (store[0] == 'S') + (store[1] == 'C') + (store[2] == '8') + (store[3] == '6');
        store_lost = right < 3;
        con_puts(right == 4 ? "CMOS store: laid out by another ROM version"
                 : !(inb(PPI_C) & PPI_C_BATTERY) ? "CMOS store: lost (the battery is low)"
                 : store_lost ? "CMOS store: lost (its mark is gone: a battery that failed?)"
                 : "CMOS store: its mark is damaged");
        if (ask_yes("; format it, erasing everything? (Y/N) ")) {
            store_format();
            mem_set(ST(ST_LOG), 0, NV_SIZE - ST_LOG);
            con_puts("CMOS store: formatted\n");
            return;
        }
        con_puts("CMOS store: kept; checking what it holds\n");
        put_mark();
        st_end();
        st_word(ST_MOVE + MV_SLOT, 0);
    } else
        recover();
    check();
    con_puts("CMOS store: kept, ");
    for (i = 0; i < NPROGS; i++)
        if (DIRENT(i)[0])
            n++;
    con_putdec(n);
    con_puts(n == 1 ? " program\n" : " programs\n");
    store_sweep();
}
