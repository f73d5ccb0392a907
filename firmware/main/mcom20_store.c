/* MCOM-20, part 2: the CMOS store kept whole across power cuts
 * (docs/store.md).  Whenever the power goes, every change leaves the store
 * as it was or as it was meant to be:
 *
 * - A change in place (a location, a limit, the directory) goes through
 *   the undo journal: the old bytes are copied aside, the journal marked
 *   valid (one byte: the copy is whole), the change made, the mark
 *   cleared.  At power-on a valid journal means a change was cut short:
 *   the old bytes go back.
 * - A program is saved by writing its image into the free space behind
 *   every live one, then switching the directory (journaled): until that
 *   switch the old program stands.  So a save needs room for both copies.
 * - The heap is packed again after a save or an FDEL by moving images
 *   down, each move held in the move record (slot, source, destination,
 *   length, bytes done); it copies in pieces no longer than the gap it
 *   closes, so a piece cut short can be copied again from an untouched
 *   source: at power-on a move under way is finished.
 * - INITIAL marks the store "formatting" first; a format cut short is
 *   finished at power-on.
 *
 * Every word of these records is written by one 8086 instruction (a
 * store of AX), so a cut leaves it old or new, never half. */
#include "board.h"
#include "arm.h"
#include "io.h"
#include "conio.h"
#include "lang.h"

#define DIRJ (NPROGS * DIR_SIZE + 2)        /* the directory and its checksum, journaled together */

static long default_limits[8] = ARM_LIMITS;

/* A word of the store, written in one instruction. */
static void st_word(off, v)
unsigned off;
unsigned v;
{
    *(unsigned *)ST(off) = v;
}

/* ---- the undo journal ---------------------------------------------------- */
void st_begin(off, n)
unsigned off;
int n;
{
    mem_move(ST(ST_UNDO + UNDO_DATA), ST(off), n);
    st_word(ST_UNDO + UNDO_ADDR, off);
    st_word(ST_UNDO + UNDO_LEN, n);
    store[ST_UNDO + UNDO_VALID] = 1;
}

void st_end()
{
    store[ST_UNDO + UNDO_VALID] = 0;
}

/* A 16-bit checksum: rotate left, add the byte. */
unsigned st_sum(p, n)
char *p;
unsigned n;
{
    unsigned s = 0;
    while (n--)
        s = (s << 1 | s >> 15) + (unsigned char)*p++;
    return s;
}

static unsigned dir_sum()
{
    return st_sum(ST(ST_DIR), NPROGS * DIR_SIZE);
}

/* The directory's checksum brought up to date (inside a journaled change). */
static void dir_seal()
{
    st_word(ST_DIRSUM, dir_sum());
}

/* ---- INITIAL and a blank store ------------------------------------------- */
static void format_tables()
{
    int i;
    mem_set(ST(ST_SPEED), 0, ST_HEAP - ST_SPEED);
    for (i = 0; i < 8; i++)
        put32(ST(ST_LIMITS + 4 * i), default_limits[i]);
    store[ST_SPEED] = 100;
    dir_seal();
}

/* The store's mark ("SC86" and the layout), the formatting mark cleared. */
static void put_mark()
{
    store[0] = 'S';
    store[1] = 'C';
    store[2] = '8';
    store[3] = '6';
    store[4] = ST_VERSION;
    store[ST_FORMATTING] = 0;
}

void store_format()
{
    store[ST_FORMATTING] = 1;                /* from here on, power-on finishes it */
    format_tables();
    put_mark();
}

/* ---- the program directory and the heap ----------------------------------- */
int prog_find(name)
char *name;
{
    int i;
    for (i = 0; i < NPROGS; i++)
        if (DIRENT(i)[0] && str_eq(DIRENT(i), name))
            return i;
    return -1;
}

/* Program i failed its checksum at power-on?  Then say so (for `what`). */
int prog_damaged(i, what)
int i;
char *what;
{
    if (!(DIRENT(i)[DIR_FLAGS] & DIR_DAMAGED))
        return 0;
    con_puts("? ");
    con_puts(what);
    con_puts(": ");
    con_puts(DIRENT(i));
    con_puts(" is damaged (its checksum failed at power-on); FDEL it\n");
    return 1;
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

/* The move under way (ST_MOVE), to its end: the rest copied in pieces no
 * longer than the gap, the directory pointed at the new place, the
 * record cleared.  Also what power-on does with a move cut short. */
static void move_finish()
{
    char *m = ST(ST_MOVE);
    unsigned src = get16(m + MV_SRC), dst = get16(m + MV_DST), len = get16(m + MV_LEN);
    unsigned done = get16(m + MV_DONE), k, gap = src - dst;
    int slot = get16(m + MV_SLOT) - 1;
    while (done < len) {
        k = len - done < gap ? len - done : gap;
        mem_move(ST(dst + done), ST(src + done), k);
        done += k;
        st_word(ST_MOVE + MV_DONE, done);
    }
    st_begin(ST_DIR, DIRJ);
    put16(DIRENT(slot) + DIR_OFFSET, dst);
    dir_seal();
    st_end();
    st_word(ST_MOVE + MV_SLOT, 0);
}

/* Pack the heap: each image, lowest first, moved down onto the end of the
 * one before. */
static void compact()
{
    unsigned pos = ST_HEAP, off, best;
    int i, slot;
    for (;;) {
        slot = -1;
        best = 0xFFFFu;
        for (i = 0; i < NPROGS; i++)
            if (DIRENT(i)[0]) {
                off = get16(DIRENT(i) + DIR_OFFSET);
                if (off >= pos && off < best) {
                    best = off;
                    slot = i;
                }
            }
        if (slot < 0)
            return;
        if (best > pos) {
            st_word(ST_MOVE + MV_SRC, best);
            st_word(ST_MOVE + MV_DST, pos);
            st_word(ST_MOVE + MV_LEN, get16(DIRENT(slot) + DIR_BYTES));
            st_word(ST_MOVE + MV_DONE, 0);
            st_word(ST_MOVE + MV_SLOT, slot + 1);    /* the move begins */
            move_finish();
        }
        pos += get16(DIRENT(slot) + DIR_BYTES);
    }
}

/* Remove program i (FDEL); the heap packed again. */
void prog_delete(i)
int i;
{
    st_begin(ST_DIR, DIRJ);
    mem_set(DIRENT(i), 0, DIR_SIZE);
    dir_seal();
    st_end();
    compact();
}

/* Save an image under `name`: written beside the old one, then the
 * directory switched.  0, or -1 with the reason printed. */
int prog_save(name, img, bytes)
char *name;
char *img;
int bytes;
{
    int i = prog_find(name), k = i;
    unsigned at = heap_end(), room = ST_END - at;
    if ((unsigned)bytes > room) {
        con_puts("? the CMOS store is full: ");
        con_putdec(room);
        con_puts(" bytes free, ");
        con_putdec(bytes);
        con_puts(" needed (a program is saved beside its old copy); nothing saved\n");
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
    }
    mem_move(ST(at), img, bytes);            /* (free space: nothing live changes) */
    st_begin(ST_DIR, DIRJ);                  /* the switch */
    mem_set(DIRENT(k), 0, DIR_SIZE);
    str_cat(DIRENT(k), 0, name, NAME_MAX);   /* (NUL padded: the entry was cleared) */
    put16(DIRENT(k) + DIR_LINES, get16(img));
    put16(DIRENT(k) + DIR_OFFSET, at);
    put16(DIRENT(k) + DIR_BYTES, bytes);
    put16(DIRENT(k) + DIR_SUM, st_sum(ST(at), bytes));
    dir_seal();
    st_end();
    compact();                               /* the old copy's room, free again */
    return 0;
}

/* ---- power-on ------------------------------------------------------------- */
static int magic_ok()
{
    return store[0] == 'S' && store[1] == 'C' && store[2] == '8' && store[3] == '6' &&
           store[4] == ST_VERSION;
}

static int blank()
{
    int i;
    for (i = 0; i < ST_HEAP; i++)
        if (store[i])
            return 0;
    return 1;
}

/* A change the power cut short: undone, or (a move, a format) finished. */
static void recover()
{
    if (store[ST_FORMATTING]) {
        store_format();
        con_puts("CMOS store: INITIAL had been cut short by a power cut: finished\n");
        return;
    }
    if (store[ST_UNDO + UNDO_VALID]) {
        unsigned n = get16(ST(ST_UNDO + UNDO_LEN));
        unsigned off = get16(ST(ST_UNDO + UNDO_ADDR));
        if (n <= UNDO_MAX && off < ST_HEAP && off + n <= ST_HEAP)
            mem_move(ST(off), ST(ST_UNDO + UNDO_DATA), n);
        st_end();
        con_puts("CMOS store: a change had been cut short by a power cut: undone\n");
    }
    if (get16(ST(ST_MOVE + MV_SLOT))) {
        move_finish();
        con_puts("CMOS store: a program being moved when the power went: moved\n");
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
    if (!name_ok(d) || off < ST_HEAP || n < IMG_LINES || n > EDIT_MAX || n > ST_END - off ||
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
        if (!d[0])
            continue;
        if (!entry_ok(i, what)) {
            what[i] = 1;
            told("directory entry", name_ok(d) ? d : "(a garbled name)", " is damaged: dropped");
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
    if (!store[ST_SPEED] || (unsigned char)store[ST_SPEED] > 100) {
        store[ST_SPEED] = 100;
        told("SPEED was out of range:", 0, " 100 again");
    }
    for (a = 0; a < 4; a++) {
        lo = get32(ST(ST_LIMITS + 8 * a));
        hi = get32(ST(ST_LIMITS + 8 * a + 4));
        if (lo >= hi || lo < default_limits[2 * a] || hi > default_limits[2 * a + 1]) {
            st_begin(ST_LIMITS + 8 * a, 8);
            put32(ST(ST_LIMITS + 8 * a), default_limits[2 * a]);
            put32(ST(ST_LIMITS + 8 * a + 4), default_limits[2 * a + 1]);
            st_end();
            told("the soft limits of", axis_names[a], " were out of range: the mechanical range again");
        }
    }
}

/* At power-on: keep what the battery kept, finish or undo what a power
 * cut interrupted, say what is damaged; format only a blank store, or
 * one the operator agrees to lose. */
void store_open()
{
    int i, n = 0;
    if (!magic_ok()) {
        if (blank()) {
            store_format();
            con_puts("CMOS store: blank, formatted\n");
            return;
        }
        con_puts(store[0] == 'S' && store[1] == 'C' && store[2] == '8' && store[3] == '6'
                 ? "CMOS store: laid out by another ROM version" : "CMOS store: its mark is damaged");
        if (ask_yes("; format it, erasing everything? (Y/N) ")) {
            store_format();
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
