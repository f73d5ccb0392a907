/* MCOM-30, teach mode's pendant display (docs/pendant.md): two rows of
 * PND_COLS characters -- the mode, the axis and the jog speed; the axis'
 * value or a message -- kept up to date while the arm jogs, without ever
 * making the jog wait for the serial line. */
#include "board.h"
#include "arm.h"
#include "io.h"
#include "conio.h"
#include "lang.h"
#include "servo.h"
#include "exec.h"
#include "mcom30.h"
#include "teach.h"

/* ---- the pendant's display -------------------------------------------
 * Two rows of PND_COLS characters, each sent as STX, the row's digit, the
 * characters, ETX when it has changed -- a byte whenever the transmitter
 * is free, so that jogging never waits for the 9600-baud line. */
static char d_want[2][PND_COLS + 1], d_sent[2][PND_COLS + 1];
static char d_frame[PND_COLS + 3];
static int d_len, d_at;
static char d_msg[PND_COLS + 1];   /* row 2 instead of the pose, until the next jog */
static char *speed_names[NSPEEDS] = {" LOW", " MED", "HIGH"};
static char *world_names[4] = {"X", "Y", "Z", "R"};
static unsigned d_built;           /* when the rows were last built (ticks) */
static int d_stale;                /* a key changed what they show */
static int d_fresh;                /* rows built and not yet compared with what was sent */
#define DISPLAY_TICKS 10           /* the pose on the display: ten times a second */

static void pad(row, n)
char *row;
int n;
{
    while (n < PND_COLS)
        row[n++] = ' ';
    row[PND_COLS] = 0;
}

/* "J1  -123.45 deg": the axis' name, its value, the unit. */
static void value_row(row)
char *row;
{
    char num[14];
    long v;
    int n, k, mm = t_axis == 2 || (t_world && t_axis < 2);
    if (t_world)
        v = t_pose[t_axis];
    else {
        v = t_j[t_axis];
        if (t_axis != 2)
            v /= 100;                             /* 0.0001 deg -> 0.01 */
    }
    n = str_cat(row, 0, t_world ? world_names[t_axis] : axis_names[t_axis], PND_COLS);
    k = fixed_text(num, v, 2);
    while (n < PND_COLS - 4 - k)
        row[n++] = ' ';
    n = str_cat(row, n, num, PND_COLS);
    str_cat(row, n, mm ? " mm" : " deg", PND_COLS);
    pad(row, str_len(row));
}

static void build_rows()
{
    int n = str_cat(d_want[0], 0, t_world ? "WORLD " : "JOINT ", PND_COLS);
    n = str_cat(d_want[0], n, t_world ? world_names[t_axis] : axis_names[t_axis], PND_COLS);
    while (n < PND_COLS - 4)
        d_want[0][n++] = ' ';
    str_cat(d_want[0], n, speed_names[t_speed], PND_COLS);
    if (d_msg[0]) {
        str_cat(d_want[1], 0, d_msg, PND_COLS);
        pad(d_want[1], str_len(d_want[1]));
    } else
        value_row(d_want[1]);
}

/* Send what the transmitter takes now; with nothing left to send, start
 * the next row that differs from what the pendant shows. */
void display_pump()
{
    int r;
    while (d_at < d_len && (inb(PND_STAT) & 1))
        outb(PND_DATA, d_frame[d_at++]);
    if (d_at < d_len)
        return;
    if (d_stale || ticks[0] - d_built >= DISPLAY_TICKS) {
        build_rows();
        d_built = ticks[0];
        d_stale = 0;
        d_fresh = 1;
    }
    if (!d_fresh)
        return;
    for (r = 0; r < 2; r++)
        if (!str_eq(d_want[r], d_sent[r])) {
            mem_move(d_sent[r], d_want[r], PND_COLS + 1);
            d_frame[0] = PND_STX;
            d_frame[1] = '1' + r;
            mem_move(d_frame + 2, d_want[r], PND_COLS);
            d_frame[PND_COLS + 2] = PND_ETX;
            d_len = PND_COLS + 3;
            d_at = 0;
            return;
        }
    d_fresh = 0;                         /* both rows as shown */
}

/* Both rows out, waiting for the line (leaving TEACH). */
void display_flush()
{
    d_stale = 1;
    while (d_at < d_len || d_stale || d_fresh) {
        display_pump();
        if (d_at < d_len)
            irq_wait();
    }
}

/* Row 2 shows `text` instead of the pose ("" for the pose again). */
void say(text)
char *text;
{
    str_cat(d_msg, 0, text, PND_COLS);
    d_stale = 1;
}

/* Entering TEACH: the pendant shows nothing of ours yet. */
void display_reset()
{
    d_msg[0] = d_sent[0][0] = d_sent[1][0] = 0;
    d_len = d_at = 0;
    d_stale = 1;
}
