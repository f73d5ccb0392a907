; servo.asm -- the servo board's EPROM (8085A), assembled by tools/asm85.py.
;
; Every 2 ms the 8155 timer raises RST 7.5 and TICK runs the servo loop.
; First the setpoints: the main board appends 10 ms segments to a ring in
; dual-port RAM (DP_RING: per axis a 24-bit step and a feed-forward, and
; a length in ticks); the foreground puts the next one in the segment
; buffer TICK is not using, and TICK switches to it when the last is done,
; adding each axis' step to its setpoint on every tick of it, so the
; setpoints move every 2 ms.  Then for each of J1, J2, Z and J4 under
; closed-loop control (DP_SERVO):
;     out = P - D + O + FF          (DAC least significant bits, +-2047)
;     P = Kp x e / 8      e = setpoint - count, clamped to +-255, Kp 0..127
;     D = Kd x de / 2     de = e - e at the last tick, clamped to +-255, Kd 0..127
;     O = I + 4 x bias    computed by the foreground (below)
;     FF                  the segment's feed-forward (the main board's planner)
; and the 12-bit DAC is written.  An axis off the loop gets 0 V, its
; amplifier off, and its setpoint follows the count (so that switching it on
; holds it where it stands).  A following error beyond DP_FLIMIT (in the
; tick) or a limit switch made on an axis under control (in the foreground)
; switches every amplifier off, reports the axis in DP_FAULT and raises IRQ3;
; so do the foreground's monitors (MON, HEART: docs/faults.md) -- an
; amplifier's fault line, implausible counts, no counts while driven, an
; output held at full scale, the main board's heartbeat stopped.
; What need not be done inside the tick runs in the foreground after it,
; one axis per tick in turn: its 32-bit position and its integral (I =
; integral / 256, integral += e x 2^(8-Ki) while |e| < 128, within +-127 x
; 256; Ki 1..8, 0: none); and every tick the switches (the home switch's
; edges caught for ZERO-RETURN), the gripper valve, and the next segment.
; The doorbell (RST 6.5) answers the main board's commands.
; Layout of the dual-port RAM: docs/dpram.md.  Multiplies use a table of
; quarter squares (ab = Q(a+b) - Q(|a-b|), Q(n) = n*n/4), built at reset.
; The per-axis code is a macro expanded once per axis (and per segment
; buffer), so every address in it is a constant (direct LDA/STA/LHLD/SHLD
; instead of pointer arithmetic).

        INCLUDE 'servo.inc'

RAMAX   EQU     2800H           ; per axis, RSIZE bytes, below
RSIZE   EQU     16
R_COUNT EQU     0               ;  the count at the last tick (TICK)
R_INTEG EQU     2               ;  the integral (foreground)
R_LASTE EQU     4               ;  e at the last tick (TICK)
R_OFFS  EQU     6               ;  O = I + 4 x bias (foreground)
R_POSC  EQU     10              ;  the count the 32-bit position was last brought up to (foreground)
R_FRAC  EQU     13              ;  the setpoint's fraction, 1/256 count (TICK)
RLEFT   EQU     2840H           ; ticks left in the segment
TICKED  EQU     2841H           ; set by TICK, cleared by the foreground
ESGN    EQU     2843H           ; e's sign (80h: negative)
VSGN    EQU     2844H           ; de's sign
PTERM   EQU     2846H           ; P - D, signed
CURSEG  EQU     2848H           ; which segment buffer TICK moves the setpoints by (0, 1)
NREADY  EQU     2849H           ; the other buffer holds the next segment (foreground -> TICK)
OZERO   EQU     284AH           ; the other buffer holds zeros: a stand (foreground -> TICK)
SEG0    EQU     2860H           ; two segment buffers, each laid out as a ring entry
SEG1    EQU     2880H           ;  (RING_LAYOUT): the foreground fills one while TICK uses the other
MONAX   EQU     28A0H           ; the monitors' state per axis, MSIZE bytes (MON, servo_fg.asm)
MSIZE   EQU     16
M_C1    EQU     0               ;  the count at the last look
M_D1    EQU     2               ;  the counts between the last two looks
M_T1    EQU     4               ;  the last look's tick (DP_TICKS' low byte)
M_T2    EQU     5               ;  the look's before
M_JUMPF EQU     6               ;  TICK: the count jumped 512 or more in a tick
M_SATF  EQU     7               ;  TICK: the output was clamped at full scale
M_NOCNT EQU     8               ;  looks running with no counts while the error stands at its clamp
M_SAT   EQU     9               ;  looks running with the output clamped
M_HEART EQU     28E0H           ; DP_HEART as last seen
M_SILENT EQU    28E1H           ; passes it has not moved
TESTREQ EQU     28E2H           ; the main board asked for the self-test (BELL -> foreground)
M_AMPS  EQU     28E3H           ; DP_SERVO as the amplifiers were last switched for (AMPS)
PASSES  EQU     28E4H           ; the foreground's passes, mod 256 (BACK's and MON's turns)
RAMEND  EQU     28E5H           ; (cleared at reset from RAMAX)
NOCOUNT_LOOKS EQU 5             ; 5 looks (~40 ms) driven hard with no count: nothing turns
SAT_LOOKS EQU   25              ; 25 looks (~200 ms) clamped at full scale: an overload (the demo never clamps)
SILENT_PASSES EQU 25            ; 25 passes (50 ms) without the main board's tick (it ticks every 10 ms)
RAMFREE EQU     2900H           ; free RAM the self-test may write, to the stack's deepest use
RAMFREEN EQU    0200H
NOCOUNT_TICKS EQU 10            ; 20 ms driven hard with no count: nothing turns
SAT_TICKS EQU   100             ; 200 ms at full scale: an overload (the demo never reaches it)
SILENT_TICKS EQU 25             ; 50 ms without the main board's tick (it ticks every 10 ms)
STACK   EQU     2C00H           ; grows down from here
QL      EQU     2C00H           ; Q(n) low bytes, n = 0..511 (two pages)
QH      EQU     2E00H           ; Q(n) high bytes
ARHL    EQU     10H             ; the undocumented 8085 ARHL: HL >>= 1, arithmetic

        INCLUDE 'servo_fg.asm'          ; the foreground's per-axis macros


        ORG     0000H                   ; RESET
        JMP     START

        ORG     0024H                   ; TRAP: the E-stop chain opened
        JMP     ESTOP

        ORG     002CH                   ; RST 5.5: spare
        EI
        RET

        ORG     0034H                   ; RST 6.5: the doorbell
        JMP     BELL

        ORG     003CH                   ; RST 7.5: the 2 ms tick
        JMP     TICK

        ORG     0040H
START:  XRA     A                       ; a cold start: no fault, the gripper open
        STA     DP_FAULT
        STA     DP_GRIP
        STA     SERVO_IO + SIO_SLOT * GRIP_SLOT + SIO_AMP
        LXI     SP,STACK
        CALL    QINIT                   ; (~15 ms: at a cold start only -- the main
                                        ;  board takes a restart that long for a hung board)
; TRAP's handler comes back here once the E-stop chain has closed: the fault
; it reported stays for the main board to clear, the gripper holds on.
; Its first tick comes within 2 ms of the chain closing (the main board
; watches DP_TICKS from then on).
WARM:   LXI     SP,STACK
        CALL    AMPOFF
        LXI     H,0
        SHLD    DP_TICKS
        XRA     A
        STA     DP_REPLY
        STA     DP_SERVO
        LXI     H,FLIMIT0
        SHLD    DP_FLIMIT
        STA     DP_RTAIL                ; the ring is empty
        STA     DP_RHEAD
        STA     DP_RBUSY
        ; This firmware's RAM from zero, then the 32-bit positions start at the
        ; counts where the arm stands (no jump on the first tick).
        LXI     H,RAMAX
        MVI     C,RAMEND - RAMAX
        XRA     A
CLR:    MOV     M,A
        INX     H
        DCR     C
        JNZ     CLR
        LXI     H,SERVO_IO + SIO_ENC_LO
        LXI     D,RAMAX + R_POSC
        MVI     C,NAXES
SEED:   MOV     A,M                     ; low byte: latches
        STAX    D
        INX     H
        INX     D
        MOV     A,M
        STAX    D
        MOV     A,L
        ADI     SIO_SLOT - 1
        MOV     L,A
        MOV     A,E
        ADI     RSIZE - 1
        MOV     E,A
        DCR     C
        JNZ     SEED
        LHLD    RAMAX + R_POSC          ; and the position registers too, and
        SHLD    DP_AXIS + AX_ACTUAL     ; the counts at the last tick (so that
        SHLD    RAMAX + R_COUNT         ; the first tick's change is no jump)
        LHLD    RAMAX + RSIZE * 1 + R_POSC
        SHLD    DP_AXIS + AX_SIZE * 1 + AX_ACTUAL
        SHLD    RAMAX + RSIZE * 1 + R_COUNT
        LHLD    RAMAX + RSIZE * 2 + R_POSC
        SHLD    DP_AXIS + AX_SIZE * 2 + AX_ACTUAL
        SHLD    RAMAX + RSIZE * 2 + R_COUNT
        LHLD    RAMAX + RSIZE * 3 + R_POSC
        SHLD    DP_AXIS + AX_SIZE * 3 + AX_ACTUAL
        SHLD    RAMAX + RSIZE * 3 + R_COUNT
        ; 8155 timer: 6144 counts, continuous pulses (M2 M1 = 11), then start it.
        MVI     A,LOW SERVO_TICK_COUNT
        OUT     S55_TLO
        MVI     A,HIGH SERVO_TICK_COUNT + 0C0H
        OUT     S55_THI
        MVI     A,0C0H                  ; TM = start; ports A, B, C inputs
        OUT     S55_CMD
        ; SIM: mask set enable, reset the 7.5 latch; 7.5 and 6.5 on, 5.5 masked.
        MVI     A,19H
        SIM
        EI
; The foreground: a pass after each tick.  A pass that took longer than a
; tick does not lose the next one: a tick that came meanwhile is seen
; before halting.  (Interrupts stay on: a tick in the few T-states between
; the look and the HLT is taken at the next wake, 2 ms on, rather than
; every tick waiting behind a DI.)
IDLE:   LDA     TESTREQ                 ; the self-test asked for (by the doorbell)?
        ORA     A
        CNZ     SELFT
        LDA     TICKED                  ; a tick since the last pass?
        ORA     A
        JNZ     PASS
        HLT
        JMP     IDLE
PASS:   XRA     A
        STA     TICKED
        LDA     PASSES                  ; the passes, counted: whose turn it is
        INR     A
        STA     PASSES
        AMPS                            ; the amplifiers of the axes now under control
        SWITCH  0
        SWITCH  1
        SWITCH  2
        SWITCH  3
        LDA     DP_GRIP                 ; the gripper valve, as the main board wants it
        ANI     AMP_ON
        STA     SERVO_IO + SIO_SLOT * GRIP_SLOT + SIO_AMP
        LIMIT   0, 01H
        LIMIT   1, 02H
        LIMIT   2, 04H
        LIMIT   3, 08H
        LDA     PASSES
        ANI     NAXES - 1
        MOV     B,A                     ; the axis whose integral moves now
        BACK    0, 01H
        BACK    1, 02H
        BACK    2, 04H
        BACK    3, 08H
        HEART                           ; the monitors (docs/faults.md): the main board's heartbeat,
        LDA     PASSES                  ; and the axis whose turn it is (four passes each)
        RRC
        RRC
        ANI     NAXES - 1
        MON     0, 01H, MONX
        MON     1, 02H, MONX
        MON     2, 04H, MONX
        MON     3, 08H, MONX
MONX:
        ; the next segment from the ring into the buffer TICK is not using
        LDA     NREADY
        ORA     A
        JNZ     IDLE
        LDA     DP_RHEAD
        MOV     B,A
        LDA     DP_RTAIL
        CMP     B
        JZ      ZERO                    ; nothing waiting: zeros ready for the stand
        MOV     B,A                     ; the entry: DP_RING + 32 x tail
        RLC
        RLC
        RLC
        RLC
        RLC
        ADI     LOW DP_RING
        MOV     L,A
        MVI     H,HIGH DP_RING
        XRA     A
        STA     OZERO                   ; (not zeros any more)
        CALL    OTHER
        MVI     C,RE_TICKS + 1
FILL1:  MOV     A,M
        STAX    D
        INX     H
        INX     D
        DCR     C
        JNZ     FILL1
        DI                              ; handed over at once: the main board must
        MVI     A,1                     ; never see the ring empty and the servo
        STA     DP_RBUSY                ; idle while a segment is still to run
        STA     NREADY
        MOV     A,B
        INR     A
        ANI     RING_N - 1
        STA     DP_RTAIL
        EI
        JMP     IDLE
ZERO:   LDA     OZERO                   ; the other buffer all zeros, once
        ORA     A
        JNZ     IDLE
        CALL    OTHER
        MVI     C,RE_TICKS
        XRA     A
ZERO2:  STAX    D
        INX     D
        DCR     C
        JNZ     ZERO2
        INR     A
        STA     OZERO
        JMP     IDLE

        INCLUDE 'servo_tick.asm'        ; TICK: the servo loop, every 2 ms

; DE = the segment buffer TICK is not using (the foreground's to fill).
OTHER:  LXI     D,SEG1
        LDA     CURSEG
        ORA     A
        RZ
        LXI     D,SEG0
        RET

; |e| > 255 (DE = e): CY set if beyond DP_FLIMIT (a fault), else A = 255
; and C = e's sign.
BIGE:   MVI     C,0
        MOV     A,D
        ORA     A
        JP      BG1
        XRA     A
        SUB     E
        MOV     E,A
        MVI     A,0
        SBB     D
        MOV     D,A                     ; DE = |e|
        MVI     C,80H
BG1:    LHLD    DP_FLIMIT
        MOV     A,L
        SUB     E
        MOV     A,H
        SBB     D                       ; CY: |e| > the limit
        MVI     A,0FFH
        RET

; A fault on axis A: every amplifier off, reported (DP_FAULT: 10h x the
; kind + axis + 1), IRQ3.  FAULT: a following error; FAULTL: a limit switch;
; FAULTC: A is DP_FAULT's byte already (the monitors').
FAULTL: ADI     21H
        JMP     FAULTC
FAULT:  ADI     11H
FAULTC: STA     DP_FAULT
        STA     SIO_IRQ_MAIN
        CALL    AMPOFF
        XRA     A
        STA     DP_SERVO                ; the axes after this one go off too
        RET

; The quarter squares Q(n) = n*n/4, n = 0..511: Q(n+1) = Q(n) + (n+1)/2.
QINIT:  LXI     B,0                     ; Q(n)
        LXI     D,0                     ; n
QI1:    MOV     L,E
        MVI     A,HIGH QL
        ADD     D
        MOV     H,A
        MOV     M,C
        ADI     2
        MOV     H,A
        MOV     M,B
        INX     D
        MOV     H,D
        MOV     L,E
        DB      10H                     ; ARHL: (n+1)/2
        DAD     B
        MOV     B,H
        MOV     C,L
        MOV     A,D
        CPI     2
        JNZ     QI1
        RET

; RST 6.5: a command from the main board in dual-port RAM.
BELL:   PUSH    PSW
        PUSH    H
        STA     SIO_DOORBELL            ; any write drops the doorbell latch
        LDA     DP_CMD
        CPI     CMD_TEST
        JNZ     BELLP
        STA     TESTREQ                 ; (the foreground runs it: too long for here)
        JMP     BELLX
BELLP:  CPI     CMD_PING
        JNZ     BELLX
        LDA     DP_ARGS                 ; PING n: answer n and the tick count
        STA     DP_REPLY_DATA
        LHLD    DP_TICKS
        SHLD    DP_REPLY_DATA+1
        MVI     A,CMD_PING + REPLY_DONE
        STA     DP_REPLY
        STA     SIO_IRQ_MAIN            ; tell the main board (IRQ3)
BELLX:  POP     H
        POP     PSW
        EI
        RET

        INCLUDE 'servo_test.asm'        ; SELFT: the board's self-test (CMD_TEST)

; TRAP, the E-stop chain opened: every amplifier off (the brake on), the
; main board told (DP_FAULT: FAULT_ESTOP, and IRQ3); then wait for the chain
; to close again (the 8155's PA0) and start afresh (WARM): the main board
; homes the arm again before it moves, which clears the fault.
ESTOP:  CALL    AMPOFF
        XRA     A
        STA     DP_SERVO
        MVI     A,FAULT_ESTOP
        STA     DP_FAULT
        STA     SIO_IRQ_MAIN
ESTOPL: IN      S55_PA
        ANI     S55_PA_ESTOP
        JZ      ESTOPL
        JMP     WARM

; Every axis: amplifier disabled, brake applied.  (Not the gripper: a
; fault does not drop what it holds.)
AMPOFF: XRA     A
        STA     SERVO_IO + SIO_SLOT * 0 + SIO_AMP
        STA     SERVO_IO + SIO_SLOT * 1 + SIO_AMP
        STA     SERVO_IO + SIO_SLOT * 2 + SIO_AMP
        STA     SERVO_IO + SIO_SLOT * 3 + SIO_AMP
        RET

        END
