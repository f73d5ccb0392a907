/* MCOM-30, part 4: teach mode (the paper's TEACH: "the program needed for
 * control with the teaching pendant").
 *
 * TEACH [prog] hands the arm to the pendant (docs/pendant.md): its keys
 * choose an axis, a jog speed and joint or world mode, and jog the arm
 * while + or - is held (mcom30_jog.c); RECORD stores the pose; the
 * pendant's display (mcom30_pendant.c) follows it all.
 *
 * RECORD names the pose itself: the first free name of the program's
 * first four letters and a letter (TEACH PICK: PICKA, PICKB, ...), or P
 * and a letter without a program; teaching a program, it also appends
 * MOVE name (joint mode) or MOVES name (world mode: a straight move),
 * as the editor's T and TS do.  DELETE takes the last RECORD back.  EXIT
 * on the pendant, or ESC / Ctrl-C on the console, saves the program and
 * returns to the monitor. */
#include "board.h"
#include "arm.h"
#include "io.h"
#include "conio.h"
#include "lang.h"
#include "servo.h"
#include "exec.h"
#include "mcom30.h"
#include "teach.h"

#define MAX_REC 26                 /* a name's last letter: A..Z */

int t_world, t_axis, t_speed;      /* the operator's choices (mode, axis, jog speed) */
int t_key, t_latch;
static unsigned t_seen;
static int t_pending;              /* a key that waits for the jog to stop (the keys after it
                                    * wait in the pendant's receive ring) */
static int t_exit;

/* RECORD's names this TEACH, for DELETE. */
static char t_names[MAX_REC][NAME_MAX + 1];
static int t_nrec, t_prog;
static char t_prefix[NAME_MAX];

/* ---- RECORD and DELETE -------------------------------------------------- */

/* The first free name of the prefix and a letter: 0, or -1. */
static int free_name(name)
char *name;
{
    char text[16];
    int n = str_cat(name, 0, t_prefix, NAME_MAX), k;
    for (k = 0; k < 26; k++) {
        name[n] = 'A' + k;
        name[n + 1] = 0;
        str_cat(text, str_cat(text, 0, "MOVE ", 15), name, 15);
        if (loc_find(name) < 0 && !inter_line(text))
            return 0;
    }
    return -1;
}

static void record()
{
    char name[NAME_MAX + 1], msg[PND_COLS + 1];
    int r;
    if (t_nrec == MAX_REC || free_name(name)) {
        con_puts("? RECORD: no free location name left (");
        con_puts(t_prefix);
        con_puts("A..Z)\n");
        say("NO FREE NAME");
        return;
    }
    if (motion_settle())
        return;
    if (t_prog) {
        edit_to_end();
        r = edit_teach(name, t_world ? "MOVES" : "MOVE", "RECORD");
    } else {
        arm_pose();
        r = loc_store(name, kin_pose, "RECORD");
    }
    if (r) {
        say("NOT RECORDED");
        return;
    }
    mem_move(t_names[t_nrec++], name, NAME_MAX + 1);
    con_puts("RECORD ");
    con_puts(name);
    if (t_prog) {
        con_puts(": ");
        con_puts(t_world ? "MOVES " : "MOVE ");
        con_puts(name);
        con_puts(" added to ");
        con_puts(edit_name);
    }
    con_puts("\n");
    str_cat(msg, str_cat(msg, 0, "REC ", PND_COLS), name, PND_COLS);
    say(msg);
}

static void undo()
{
    char msg[PND_COLS + 1];
    int i;
    char *name;
    if (!t_nrec) {
        say("NOTHING TO DEL");
        return;
    }
    name = t_names[--t_nrec];
    if (t_prog)
        edit_drop_last();
    i = loc_find(name);
    if (i >= 0)
        loc_unset(i);
    if (!t_prog)
        store_sweep();                   /* (teaching a program: its save sweeps) */
    con_puts("DELETE ");
    con_puts(name);
    con_puts(t_prog ? ": the location and its line taken back\n" : ": the location taken back\n");
    str_cat(msg, str_cat(msg, 0, "DEL ", PND_COLS), name, PND_COLS);
    say(msg);
}

/* ---- the keys ----------------------------------------------------------- */
static void key(b)
int b;
{
    int dir = b == PK_JOGP || b == (PK_JOGP | PK_RELEASE) ? 1 : -1;
    if (b == PK_JOGP || b == PK_JOGM) {
        if (t_latch != dir) {
            t_key = dir;
            t_seen = ticks[0];
        }
        return;
    }
    if (b == (PK_JOGP | PK_RELEASE) || b == (PK_JOGM | PK_RELEASE)) {
        if (t_key == dir)
            t_key = 0;
        if (t_latch == dir)
            t_latch = 0;
        return;
    }
    if (t_dir) {                         /* the arm first stops; then the key */
        t_key = 0;
        t_pending = b;
        return;
    }
    say("");
    if (b >= PK_AXIS1 && b <= PK_AXIS4)
        t_axis = b - PK_AXIS1;
    else if (b == PK_SPEED)
        t_speed = (t_speed + 1) % NSPEEDS;
    else if (b == PK_MODE) {
        t_world = !t_world;
        if (t_world)
            jog_here();
    } else if (b == PK_RECORD)
        record();
    else if (b == PK_DELETE)
        undo();
    else if (b == PK_EXIT)
        t_exit = 1;
    t_latch = 0;
}

/* TEACH [prog] */
void mcom_teach(args)
char *args;
{
    char name[NAME_MAX + 1];
    char *p = skip_spaces(args);
    int n = 0, b;
    while (is_letter(*p) && n < NAME_MAX)
        name[n++] = *p++;
    name[n] = 0;
    if (is_letter(*p) || is_digit(*p) || !at_end(p)) {
        con_puts("? TEACH [prog]: at most one program name (letters, at most 5)\n");
        return;
    }
    if (!homed) {
        con_puts("? TEACH: the arm is not homed (ZERO-RETURN first)\n");
        return;
    }
    if (servo_fault()) {
        con_puts("? TEACH: ");
        con_puts(exec_error);
        con_puts("\n");
        return;
    }
    t_prog = n > 0;
    if (t_prog) {
        b = edit_open(name);
        if (b < 0)
            return;
        con_puts(b ? "TEACH: RECORD adds MOVE lines to " : "TEACH: RECORD adds MOVE lines to the new program ");
        con_puts(name);
        con_puts("\n");
        if (n > 4)
            name[4] = 0;
        str_cat(t_prefix, 0, name, NAME_MAX - 1);
    } else
        str_cat(t_prefix, 0, "P", NAME_MAX - 1);
    while (pnd_poll() >= 0)
        ;                                /* keys pressed before TEACH do not count */
    con_puts("TEACH: jog with the pendant; RECORD, DELETE; EXIT (or ESC here) to the monitor\n");
    t_key = t_latch = t_pending = t_exit = t_dir = t_nrec = 0;
    t_world = t_axis = t_speed = 0;     /* every TEACH starts in joint mode, J1, LOW */
    t_why = 0;
    display_reset();
    plan_sync();
    jog_here();
    while (!t_exit) {
        while (!t_pending && (b = pnd_poll()) >= 0)
            key(b);                      /* (after a key that waits, the rest wait in the ring) */
        b = con_poll();
        if (b == 27 || b == 3)
            t_exit = 1;
        if (t_key && ticks[0] - t_seen > PND_HOLD_TICKS)
            t_key = t_latch = 0;         /* no word from the held key: the cable is out */
        if (servo_fault()) {
            con_puts("! ");
            con_puts(exec_error);
            con_puts("\n");
            say((dp_peek(DP_FAULT) >> 4) == FAULT_ESTOP || !(inb(PPI_C) & PPI_C_ESTOP) ? "E-STOP" : "SERVO FAULT");
            t_dir = 0;
            break;
        }
        if (!t_dir && t_key)
            jog_begin(t_key);
        if (t_dir)
            jog_stretch();
        if (!t_dir && t_pending) {
            b = t_pending;
            t_pending = 0;
            key(b);
        }
        display_pump();
        if (!t_dir)
            wait_tick();
    }
    if (t_prog)
        edit_save();
    if (homed)
        say("MONITOR");
    display_flush();
    con_puts("TEACH: back to the monitor\n");
}
