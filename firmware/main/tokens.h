/* tokens.h -- the paper's Table 2: the manipulation commands, their token
 * numbers, code generators (INTER-COM) and executors (RUN-COM).  This is
 * the one token table: the firmware uses these defines, and the host's
 * tools/icode.py parses this file (each #define's comment gives the
 * command's name, generator, executor and record operands, in order).
 *
 * Operands, after [length][token][label] and before the closing 0:
 *   val   2 bytes, high first: an integer 0..65485, or 65486 + a variable's index
 *   sval  3 bytes: a sign (0 plus, 1 minus), then a val
 *   var   1 byte: a variable's index (0..49)
 *   loc   1 byte: a location's index (0..49)
 *   lab   1 byte: a label's index in the program's label table (0..49)
 *   rel   1 byte: 1 =, 2 <>, 3 <, 4 >, 5 <=, 6 >=
 *   op    1 byte: 1 +, 2 -, 3 *, 4 /
 *   [...] present only in the longer form (FOR ... STEP, SETI ... op)
 * The numbering gaps (3, 5, 7, 9, 16, 19, 24, 26, 29, 32, 35) are the paper's. */
#ifndef TOKENS_H
#define TOKENS_H

#define TK_CLOSE   1   /* CLOSE    inter_cl   cls_ser  */
#define TK_CLOSEI  2   /* CLOSEI   inter_cl   cli_ser  */
#define TK_DELAY   4   /* DELAY    inter_dly  dly_ser  val */
#define TK_DOWN    6   /* DOWN     inter_dwn  dwn_ser  val */
#define TK_FOR     8   /* FOR      inter_for  for_ser  var val val [val] */
#define TK_GAIN   10   /* GAIN     inter_gan  gan_ser  val val val val */
#define TK_GETP   11   /* GETP     inter_get  get_ser  loc */
#define TK_GOSUB  12   /* GOSUB    inter_gos  gos_ser  lab */
#define TK_GOTO   13   /* GOTO     inter_got  got_ser  lab */
#define TK_GOTOA  14   /* GOTO(A)  inter_goa  goa_ser  val */
#define TK_GOTOI  15   /* GOTO(I)  inter_goi  goi_ser  var */
#define TK_IF     17   /* IF       inter_if   if_ser   val rel val lab */
#define TK_IFSIG  18   /* IFSIG    inter_ifs  ifs_ser  sval lab */
#define TK_MOVE   20   /* MOVE     inter_mov  mov_ser  loc */
#define TK_XMOVE  21   /* XMOVE    inter_mvt  mvt_ser  loc val */
#define TK_MOVEP  22   /* MOVEP    inter_mvp  mvp_ser  loc */
#define TK_MOVES  23   /* MOVES    inter_mvs  mvs_ser  loc */
#define TK_NEXT   25   /* NEXT     inter_nxt  nxt_ser  var */
#define TK_OPEN   27   /* OPEN     inter_opa  opa_ser  */
#define TK_OPENI  28   /* OPENI    inter_opi  opi_ser  */
#define TK_PAUSE  30   /* PAUSE    inter_pau  pau_ser  */
#define TK_READY  31   /* READY    inter_rdy  rdy_ser  */
#define TK_REMARK 33   /* REMARK   inter_rem  rem_ser  */
#define TK_RETURN 34   /* RETURN   inter_rtn  rtn_ser  */
#define TK_SET    36   /* SET      inter_set  set_ser  loc loc */
#define TK_SETI   37   /* SETI     inter_sei  sei_ser  var val [op val] */
#define TK_SHIFT  38   /* SHIFT    inter_sht  sht_ser  loc sval sval sval */
#define TK_SIGNAL 39   /* SIGNAL   inter_sig  sig_ser  sval */
#define TK_SPEED  40   /* SPEED    inter_spd  spd_ser  val */
#define TK_STOP   41   /* STOP     inter_stp  stp_ser  */
#define TK_UP     42   /* UP       inter_up   up_ser   val */
#define TK_VPNT   43   /* VPNT     inter_vpt  vpt_ser  loc */

#define NO_LABEL  0xF0 /* the label byte of a line without a label ("FIX") */
#define VAR_BASE  65486u  /* a variable operand is VAR_BASE + its index */
#define INT_MAX_LIT 65485u

#endif
