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
; switches every amplifier off, reports the axis in DP_FAULT and raises IRQ3.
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
STACK   EQU     2C00H           ; grows down from here
QL      EQU     2C00H           ; Q(n) low bytes, n = 0..511 (two pages)
QH      EQU     2E00H           ; Q(n) high bytes
ARHL    EQU     10H             ; the undocumented 8085 ARHL: HL >>= 1, arithmetic

; An axis' switches, for the main board to see; when its home switch has
; changed, the count at this tick goes to AX_EDGE and AX_EDGES counts it:
; ZERO-RETURN's zero, caught to within a tick of the edge.
SWITCH  MACRO   N
        LDA     SERVO_IO + SIO_SLOT * N + SIO_SWITCH
        MOV     C,A
        LDA     DP_AXIS + AX_SIZE * N + AX_SWITCH
        XRA     C
        ANI     SW_HOME
        JZ      SW@@
        LHLD    RAMAX + RSIZE * N + R_COUNT
        SHLD    DP_AXIS + AX_SIZE * N + AX_EDGE
        LDA     DP_AXIS + AX_SIZE * N + AX_EDGES
        INR     A
        STA     DP_AXIS + AX_SIZE * N + AX_EDGES
SW@@:   MOV     A,C
        STA     DP_AXIS + AX_SIZE * N + AX_SWITCH
        ENDM

; A limit switch made on an axis under closed-loop control: the arm is
; beyond its range (a soft limit was passed, or it was pushed there): a
; fault of kind 2.  N: the axis, M: its bit in DP_SERVO.
LIMIT   MACRO   N, M
        LDA     DP_AXIS + AX_SIZE * N + AX_SWITCH
        ANI     SW_LOWER + SW_UPPER     ; (asm85 has no OR yet: the bits are disjoint)
        JZ      LN@@
        LDA     DP_SERVO
        ANI     M
        JZ      LN@@
        DI                              ; (TICK must not run the axes meanwhile)
        MVI     A,N
        CALL    FAULTL
        EI
LN@@:
        ENDM

; The foreground's share of one axis, on its turn (every fourth tick).  N:
; the axis, M: its bit in DP_SERVO; B: the axis whose turn it is.
BACK    MACRO   N, M
        MOV     A,B
        CPI     N
        JNZ     BX@@
        ; the position, 32 bits: += the counts moved since the last time (8 ms:
        ; far less than the 32768 counts the 16-bit difference can tell)
        LHLD    RAMAX + RSIZE * N + R_POSC
        XCHG
        LHLD    RAMAX + RSIZE * N + R_COUNT
        SHLD    RAMAX + RSIZE * N + R_POSC
        MOV     A,L
        SUB     E
        MOV     E,A
        MOV     A,H
        SBB     D
        MOV     D,A                     ; DE = v
        RAL
        SBB     A
        MOV     C,A                     ; v's sign byte, for the carry chain
        LHLD    DP_AXIS + AX_SIZE * N + AX_ACTUAL
        DAD     D
        SHLD    DP_AXIS + AX_SIZE * N + AX_ACTUAL
        LHLD    DP_AXIS + AX_SIZE * N + AX_ACTUAL + 2
        MOV     A,C
        ADC     L
        MOV     L,A
        MOV     A,C
        ADC     H
        MOV     H,A
        SHLD    DP_AXIS + AX_SIZE * N + AX_ACTUAL + 2
        ; the integral and O
        LXI     H,0                     ; off the loop, or no integral action:
        LDA     DP_SERVO                ; the integral starts afresh
        ANI     M
        JZ      BI@@
        LDA     DP_AXIS + AX_SIZE * N + AX_KI
        ORA     A
        JZ      BI@@
        LHLD    DP_AXIS + AX_SIZE * N + AX_FERR
        MOV     C,A                     ; C = Ki
        MOV     A,L                     ; only while |e| < 128: H is the sign of L
        RAL
        SBB     A
        CMP     H
        JNZ     BS@@
        MOV     A,C
BL@@:   CPI     8                       ; e x 2^(8 - Ki)
        JNC     BD@@
        DAD     H
        INR     A
        JMP     BL@@
BD@@:   XCHG
        LHLD    RAMAX + RSIZE * N + R_INTEG
        DAD     D
        MOV     A,H                     ; within +-7F00h: I = +-127 DAC steps
        ORA     A
        JM      BC@@
        CPI     7FH
        JC      BI@@
        LXI     H,7F00H
        JMP     BI@@
BC@@:   CPI     81H
        JNC     BI@@
        LXI     H,8100H
        JMP     BI@@
BS@@:   LHLD    RAMAX + RSIZE * N + R_INTEG
BI@@:   SHLD    RAMAX + RSIZE * N + R_INTEG
        MOV     E,H                     ; I: the integral's high byte
        MOV     A,H
        RAL
        SBB     A
        MOV     D,A                     ; DE = I
        LDA     DP_AXIS + AX_SIZE * N + AX_BIAS
        MOV     L,A
        RAL
        SBB     A
        MOV     H,A
        DAD     H
        DAD     H                       ; 4 x bias
        DAD     D
        SHLD    RAMAX + RSIZE * N + R_OFFS
BX@@:
        ENDM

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
START:  LXI     SP,STACK
        CALL    AMPOFF
        CALL    QINIT
        LXI     H,0
        SHLD    DP_TICKS
        XRA     A
        STA     DP_REPLY
        STA     DP_SERVO
        STA     DP_FAULT
        STA     DP_GRIP                 ; the gripper open
        STA     SERVO_IO + SIO_SLOT * GRIP_SLOT + SIO_AMP
        LXI     H,FLIMIT0
        SHLD    DP_FLIMIT
        STA     DP_RTAIL                ; the ring is empty
        STA     DP_RHEAD
        STA     DP_RBUSY
        ; This firmware's RAM from zero, then the 32-bit positions start at the
        ; counts where the arm stands (no jump on the first tick).
        LXI     H,RAMAX
        MVI     C,0A0H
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
        LHLD    RAMAX + R_POSC          ; and the position registers too
        SHLD    DP_AXIS + AX_ACTUAL
        LHLD    RAMAX + RSIZE * 1 + R_POSC
        SHLD    DP_AXIS + AX_SIZE * 1 + AX_ACTUAL
        LHLD    RAMAX + RSIZE * 2 + R_POSC
        SHLD    DP_AXIS + AX_SIZE * 2 + AX_ACTUAL
        LHLD    RAMAX + RSIZE * 3 + R_POSC
        SHLD    DP_AXIS + AX_SIZE * 3 + AX_ACTUAL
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
IDLE:   HLT
        LDA     TICKED                  ; woken by a tick (not the doorbell)?
        ORA     A
        JZ      IDLE
        XRA     A
        STA     TICKED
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
        LDA     DP_TICKS
        ANI     NAXES - 1
        MOV     B,A                     ; the axis whose integral moves now
        BACK    0, 01H
        BACK    1, 02H
        BACK    2, 04H
        BACK    3, 08H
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

; MUL8 -- DE = A x B (unsigned), by quarter squares, inline.  Uses A, C, H, L.
MUL8I   MACRO
        MOV     C,A
        ADD     B
        MOV     L,A
        MVI     A,HIGH QL
        ACI     0
        MOV     H,A
        MOV     E,M                     ; Q(a+b), low
        ADI     2
        MOV     H,A
        MOV     D,M                     ; Q(a+b), high
        MOV     A,C
        SUB     B
        JNC     MP@@
        CMA
        INR     A                       ; |a-b|
MP@@:   MOV     L,A
        MVI     H,HIGH QL
        MOV     A,E
        SUB     M
        MOV     E,A
        MVI     H,HIGH QH
        MOV     A,D
        SBB     M
        MOV     D,A
        ENDM

; NEGHL -- HL = -HL, inline.
NEGHL   MACRO
        MOV     A,L
        CMA
        MOV     L,A
        MOV     A,H
        CMA
        MOV     H,A
        INX     H
        ENDM

; A segment buffer's steps, fractions and feed-forwards zeroed (HL = 0).
ZAP     MACRO   S
        SHLD    S + RE_STEP
        SHLD    S + RE_STEP + 2
        SHLD    S + RE_STEP + 4
        SHLD    S + RE_STEP + 6
        SHLD    S + RE_FRAC
        SHLD    S + RE_FRAC + 2
        SHLD    S + RE_FF
        SHLD    S + RE_FF + 2
        SHLD    S + RE_FF + 4
        SHLD    S + RE_FF + 6
        ENDM

; One axis' update in the tick.  N: the axis, M: its bit in DP_SERVO, S:
; the segment buffer in use (the macro is expanded once for each, so that
; every address stays a constant).
AXIS    MACRO   N, M, S
        LHLD    SERVO_IO + SIO_SLOT * N + SIO_ENC_LO       ; the count: LHLD reads the low byte (which
        SHLD    RAMAX + RSIZE * N + R_COUNT ; latches the counter) before the high
        XCHG                            ; DE = the count
        ; under closed-loop control?
        LDA     DP_SERVO
        ANI     M
        JZ      OFF@@
        LDA     S + RE_FRAC + N         ; the setpoint moves on by this segment's
        MOV     C,A                     ; step: 24 bits, the fraction first
        LDA     RAMAX + RSIZE * N + R_FRAC
        ADD     C
        STA     RAMAX + RSIZE * N + R_FRAC
        LHLD    S + RE_STEP + 2 * N
        MOV     B,H
        MOV     C,L
        LHLD    DP_AXIS + AX_SIZE * N + AX_SETPT
        JNC     SF@@
        INX     H                       ; the fraction's carry
SF@@:   DAD     B
        SHLD    DP_AXIS + AX_SIZE * N + AX_SETPT
        MOV     A,L
        SUB     E
        MOV     L,A
        MOV     A,H
        SBB     D
        MOV     H,A                     ; HL = e = setpoint - count (wraps with the counter)
        SHLD    DP_AXIS + AX_SIZE * N + AX_FERR
        XCHG                            ; DE = e
        ; |e| clamped to 255 (A), its sign (C); beyond DP_FLIMIT: a fault
        MOV     A,D
        ORA     A
        JZ      EP@@
        INR     A
        JNZ     EB@@
        MOV     A,E
        ORA     A
        JZ      EB@@                    ; e = -256
        CMA
        INR     A
        MVI     C,80H
        JMP     EK@@
EP@@:   MOV     A,E
        MVI     C,0
        JMP     EK@@
EB@@:   CALL    BIGE
        JC      FL@@
EK@@:   MOV     B,A
        MOV     A,C
        STA     ESGN
        ; P = Kp x |e| / 8
        LDA     DP_AXIS + AX_SIZE * N + AX_KP
        MUL8I
        XCHG
        DB      ARHL, ARHL, ARHL
        LDA     ESGN
        ORA     A
        JP      PP@@
        NEGHL
PP@@:   SHLD    PTERM
        ; D = Kd x |de| / 2: de = e - e at the last tick (so a setpoint moving
        ; at a steady speed is followed without lag), clamped to +-255
        LHLD    RAMAX + RSIZE * N + R_LASTE
        XCHG
        LHLD    DP_AXIS + AX_SIZE * N + AX_FERR
        SHLD    RAMAX + RSIZE * N + R_LASTE ; this tick's e, for the next
        MOV     A,E
        SUB     L
        MOV     C,A
        MOV     A,D
        SBB     H
        MOV     B,A                     ; BC = -de (the code below takes -Kd x BC / 2)
        ORA     A
        JM      VN@@
        MVI     A,0FFH
        JNZ     VP@@                    ; v >= 256
        MOV     A,C
VP@@:   MVI     C,0
        JMP     VK@@
VN@@:   INR     A
        MVI     A,0FFH
        JNZ     VM@@                    ; v < -256
        XRA     A
        SUB     C
        JNZ     VM@@
        MVI     A,0FFH
VM@@:   MVI     C,80H
VK@@:   MOV     B,A
        MOV     A,C
        STA     VSGN
        LDA     DP_AXIS + AX_SIZE * N + AX_KD
        MUL8I
        XCHG
        DB      ARHL
        LDA     VSGN
        ORA     A
        JM      DN@@                    ; v < 0: -D is positive
        NEGHL
DN@@:   XCHG
        LHLD    PTERM
        DAD     D                       ; P - D
        XCHG
        LHLD    RAMAX + RSIZE * N + R_OFFS
        DAD     D
        XCHG
        LHLD    S + RE_FF + 2 * N
        DAD     D                       ; out = P - D + O + the segment's feed-forward
        MOV     A,H                     ; within +-DAC_MAX (2047)
        ORA     A
        JM      ON@@
        CPI     HIGH (DAC_MAX + 1)
        JC      OK@@
        LXI     H,DAC_MAX
        JMP     OK@@
ON@@:   CPI     HIGH (DAC_MIN - 1)
        JNC     OK@@
        LXI     H,DAC_MIN
OK@@:   MOV     A,L
        STA     SERVO_IO + SIO_SLOT * N + SIO_DAC_LO   ; DAC low
        MOV     A,H
        ADI     DAC_ZERO_HI             ; offset binary
        ANI     0FH
        STA     SERVO_IO + SIO_SLOT * N + SIO_DAC_HI   ; DAC high: converts
        MVI     A,AMP_ON + AMP_BRAKE_OFF
        STA     SERVO_IO + SIO_SLOT * N + SIO_AMP   ; amplifier on, brake released
        JMP     NX@@
FL@@:   MVI     A,N
        CALL    FAULT
        JMP     NX@@
OFF@@:  XCHG
        SHLD    DP_AXIS + AX_SIZE * N + AX_SETPT ; the setpoint follows the count
        XRA     A                       ; 0 V, amplifier off
        STA     RAMAX + RSIZE * N + R_FRAC
        STA     SERVO_IO + SIO_SLOT * N + SIO_DAC_LO
        STA     SERVO_IO + SIO_SLOT * N + SIO_AMP
        MVI     A,DAC_ZERO_HI
        STA     SERVO_IO + SIO_SLOT * N + SIO_DAC_HI
        LXI     H,0
        SHLD    RAMAX + RSIZE * N + R_LASTE ; e starts afresh
        SHLD    DP_AXIS + AX_SIZE * N + AX_FERR
NX@@:
        ENDM

; RST 7.5: the servo loop, every 2 ms.
TICK:   PUSH    PSW
        PUSH    B
        PUSH    D
        PUSH    H
        LHLD    DP_TICKS
        INX     H
        SHLD    DP_TICKS
        MVI     A,1
        STA     TICKED
        ; the setpoints' segment: go on with it, or switch to the next one
        ; (the foreground has put it in the other buffer), or stand still
        LDA     RLEFT
        ORA     A
        JNZ     SEGON
        LDA     NREADY
        ORA     A
        JZ      SEGDRY
        XRA     A
        STA     NREADY
        LDA     CURSEG
        XRI     1
        STA     CURSEG
        LDA     SEG0 + RE_TICKS
        JZ      SEGLEN
        LDA     SEG1 + RE_TICKS
SEGLEN: ORA     A                       ; (0 is taken as 1)
        JNZ     SEGON
        INR     A
SEGON:  DCR     A
        STA     RLEFT
SEGRUN: LDA     CURSEG
        ORA     A
        JNZ     AXES1
        AXIS    0, 01H, SEG0
        AXIS    1, 02H, SEG0
        AXIS    2, 04H, SEG0
        AXIS    3, 08H, SEG0
        JMP     TICKX
AXES1:  AXIS    0, 01H, SEG1
        AXIS    1, 02H, SEG1
        AXIS    2, 04H, SEG1
        AXIS    3, 08H, SEG1
        JMP     TICKX
SEGDRY: LDA     DP_RBUSY                ; the ring ran dry: the setpoints stand
        ORA     A
        JZ      SEGRUN                  ; (on a buffer of zeros already)
        XRA     A
        STA     DP_RBUSY
        LDA     DP_RDRY                 ; counted: the main board tells a stand
        INR     A                       ; in mid-move from the end of one
        STA     DP_RDRY
        LDA     OZERO                   ; the foreground has zeroed the other buffer
        ORA     A                       ; (it always has, unless it was held up):
        JZ      SEGZAP                  ; over to it
        XRA     A
        STA     OZERO
        LDA     CURSEG
        XRI     1
        STA     CURSEG
        JMP     SEGRUN
SEGZAP: LXI     H,0                     ; else zero the buffer in use here
        LDA     CURSEG
        ORA     A
        JNZ     SEGZ1
        ZAP     SEG0
        JMP     SEGRUN
SEGZ1:  ZAP     SEG1
        JMP     SEGRUN
TICKX:  POP     H
        POP     D
        POP     B
        POP     PSW
        EI
        RET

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
; kind + axis + 1), IRQ3.  FAULT: a following error; FAULTL: a limit switch.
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
        CPI     CMD_PING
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

; TRAP: amplifiers off and stay off until reset.
ESTOP:  CALL    AMPOFF
ESTOPL: HLT
        JMP     ESTOPL

; Every axis: amplifier disabled, brake applied.  (Not the gripper: a
; fault does not drop what it holds.)
AMPOFF: XRA     A
        STA     SERVO_IO + SIO_SLOT * 0 + SIO_AMP
        STA     SERVO_IO + SIO_SLOT * 1 + SIO_AMP
        STA     SERVO_IO + SIO_SLOT * 2 + SIO_AMP
        STA     SERVO_IO + SIO_SLOT * 3 + SIO_AMP
        RET

        END
