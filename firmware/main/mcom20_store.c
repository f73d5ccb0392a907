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
 * - One byte gone bad costs at most its record, and is said: each
 *   record (a variable, a location, an axis' limits, a directory entry,
 *   SPEED) carries its check, and each mark that makes power-on act
 *   (formatting, the journal, the move) is a word that no single byte
 *   makes out of another, checked with what it guards.
 *
 * Every word of these records is written by one 8086 instruction (a
 * store of AX), so a cut leaves it old or new, never half. */
#include "board.h"
#include "arm.h"
#include "io.h"
#include "conio.h"
#include "lang.h"
#include "mcom20_p.h"

long default_limits[8] = ARM_LIMITS;

/* A word of the store, written in one instruction. */
void st_word(off, v)
unsigned off;
unsigned v;
{
    *(unsigned *)ST(off) = v;
}

/* ---- checks ------------------------------------------------------------------ */
/* A 16-bit checksum: rotate left, add the byte (from `s`, to go on with one). */
static unsigned sum_on(s, p, n)
unsigned s;
char *p;
unsigned n;
{
    while (n--)
        s = (s << 1 | s >> 15) + (unsigned char)*p++;
    return s;
}

unsigned st_sum(p, n)
char *p;
unsigned n;
{
    return sum_on(0, p, n);
}

static int st_sum8(p, n)
char *p;
int n;
{
    unsigned char s = 0;
    while (n--)
        s += (unsigned char)*p++;
    return s;
}

/* A record's check byte at p[at]: its n bytes add up to 0 mod 256 (so any
 * one byte changed shows; an all-zero record, a free one, is whole). */
void st_seal(p, n, at)
char *p;
int n;
int at;
{
    p[at] = 0;
    p[at] = (char)(256 - st_sum8(p, n));
}

int st_whole(p, n)
char *p;
int n;
{
    return st_sum8(p, n) == 0;
}

/* An axis' soft limits (8 bytes) and their check word. */
unsigned lim_check(a)
int a;
{
    return ~st_sum(LIM(a), 8);
}

void lim_seal(a)
int a;
{
    put16(LIM(a) + LIM_CHECK, lim_check(a));
}

void speed_set(v)
int v;
{
    st_word(ST_SPEED, (v & 0xFF) | (~v & 0xFF) << 8);
}

/* ---- the undo journal ---------------------------------------------------- */
/* The journal's check: its address, length and old bytes. */
unsigned undo_check()
{
    unsigned n = get16(ST(ST_UNDO + UNDO_LEN));
    return ~sum_on(st_sum(ST(ST_UNDO + UNDO_ADDR), 4), ST(ST_UNDO + UNDO_DATA), n > UNDO_MAX ? 0 : n);
}

void st_begin(off, n)
unsigned off;
int n;
{
    mem_move(ST(ST_UNDO + UNDO_DATA), ST(off), n);
    st_word(ST_UNDO + UNDO_ADDR, off);
    st_word(ST_UNDO + UNDO_LEN, n);
    st_word(ST_UNDO + UNDO_SUM, undo_check());
    st_word(ST_UNDO + UNDO_VALID, UNDO_MARK);     /* the copy is whole: the change may begin */
}

void st_end()
{
    st_word(ST_UNDO + UNDO_VALID, 0);
}

unsigned dir_sum()
{
    return st_sum(ST(ST_DIR), NPROGS * DIR_SIZE);
}

/* Every directory entry's check and the directory's checksum brought up
 * to date (inside a journaled change). */
void dir_seal()
{
    int i;
    for (i = 0; i < NPROGS; i++)
        st_seal(DIRENT(i), DIR_SIZE, DIR_CHECK);
    st_word(ST_DIRSUM, dir_sum());
}

/* ---- INITIAL and a blank store ------------------------------------------- */
static void format_tables()
{
    int i;
    mem_set(ST(ST_SPEED), 0, ST_HEAP - ST_SPEED);
    for (i = 0; i < 4; i++) {
        put32(LIM(i), default_limits[2 * i]);
        put32(LIM(i) + 4, default_limits[2 * i + 1]);
        lim_seal(i);
    }
    speed_set(100);
    dir_seal();
}

/* The store's mark ("SC86" and the layout), the formatting mark cleared. */
void put_mark()
{
    store[0] = 'S';
    store[1] = 'C';
    store[2] = '8';
    store[3] = '6';
    store[4] = ST_VERSION;
    st_word(ST_FORMATTING, 0);
}

void store_format()
{
    st_word(ST_FORMATTING, FMT_MARK);        /* from here on, power-on finishes it */
    format_tables();
    if (store[4] != ST_VERSION)              /* (a layout-3 store's programs lay where the log goes) */
        mem_set(ST(ST_LOG), 0, NV_SIZE - ST_LOG);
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

unsigned heap_end()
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

/* The move record's check, for a move of directory slot + 1 `slot`: the
 * slot, source, destination and length. */
unsigned move_check(slot)
unsigned slot;
{
    return ~sum_on(slot, ST(ST_MOVE + MV_SRC), 6);
}

/* The move under way (ST_MOVE), to its end: the rest copied in pieces no
 * longer than the gap, the directory pointed at the new place, the
 * record cleared (its slot first: then no move is under way).  Also what
 * power-on does with a move cut short. */
void move_finish()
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
    mem_set(ST(ST_MOVE + MV_SRC), 0, MV_CHECK + 2 - MV_SRC);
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
            st_word(ST_MOVE + MV_CHECK, move_check(slot + 1));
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
    unsigned at = heap_end(), room = HEAP_END - at;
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
