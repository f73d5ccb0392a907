; servo_fg.asm -- the foreground's per-axis work, as macros expanded once
; per axis (servo.asm INCLUDEs it before the code).

; NEGHL -- HL = -HL, inline (TICK's too).
NEGHL   MACRO
        MOV     A,L
        CMA
        MOV     L,A
        MOV     A,H
        CMA
        MOV     H,A
        INX     H
        ENDM

; Axis N's amplifier on, its brake released, if its bit M is set in B.
AMPON   MACRO   N, M
        MOV     A,B
        ANI     M
        JZ      AN@@
        MVI     A,AMP_ON + AMP_BRAKE_OFF
        STA     SERVO_IO + SIO_SLOT * N + SIO_AMP
AN@@:
        ENDM

; The amplifiers of the axes under control switched on (brake released)
; when DP_SERVO has changed; TICK keeps an axis off the loop at 0, and a
; fault switches them all off and clears DP_SERVO (which this sees as a
; change too).  Interrupts off while it switches: TICK must not fault an
; axis in between.
AMPS    MACRO
        LDA     DP_SERVO
        MOV     B,A
        LDA     M_AMPS
        CMP     B
        JZ      AY@@                    ; (the usual pass: no change, interrupts left on)
        DI
        LDA     DP_SERVO
        MOV     B,A
        STA     M_AMPS
        AMPON   0, 01H
        AMPON   1, 02H
        AMPON   2, 04H
        AMPON   3, 08H
        EI
AY@@:
        ENDM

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
        ANI     SW_LOWER + SW_UPPER     ; (the bits are disjoint: + is their OR)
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

; The foreground's share of one axis, on its turn (every fourth pass).  N:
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

; The monitors of one axis under closed-loop control, every foreground pass
; of its turn (four passes each: (PASSES / 4) mod 4; docs/faults.md).
; Each finding is a fault of its own kind: every amplifier off, DP_FAULT and
; IRQ3, as for a following error.
;   - the amplifier's fault line (SW_AMP_FAULT on its switches byte);
;   - the encoder: its count jumped 512 or more in one tick (TICK marks
;     M_JUMPF: more than the motor can turn in a tick), or, between looks
;     one tick apart, the counts' change from one tick to the next beyond
;     what the motor could give its own rotor (MAXDDn, sim/params.py): a
;     jump, noise, a counter stuck at another value, not the joint moving;
;   - no counts between two looks while the error stands at its clamp (255
;     counts), NOCOUNT_LOOKS looks running: the loop drives and nothing
;     turns -- a dead encoder, a brake that holds, a jammed joint;
;   - the output clamped at full scale (TICK marks M_SATF) SAT_LOOKS looks
;     running: an overload.
; Off the loop, the counters start afresh.  N: the axis, M: its bit in
; DP_SERVO, X: where to go on after it; A: the axis whose turn it is.
MON     MACRO   N, M, X
        CPI     N
        JNZ     MW@@
        LDA     DP_SERVO
        ANI     M
        JZ      MZ@@
        LDA     DP_AXIS + AX_SIZE * N + AX_SWITCH
        ANI     SW_AMP_FAULT
        JNZ     MA@@
        LDA     MONAX + MSIZE * N + M_JUMPF
        ORA     A
        JNZ     MJ@@
MR@@:   LDA     DP_TICKS                ; the tick and its count as one: read again
        MOV     B,A                     ; if a tick came in between (no DI: the
        LHLD    RAMAX + RSIZE * N + R_COUNT   ; tick's latency stays one instruction)
        LDA     DP_TICKS
        CMP     B
        JNZ     MR@@
        XCHG                            ; DE = the count now, B = its tick
        LHLD    MONAX + MSIZE * N + M_C1
        MOV     A,E
        SUB     L
        MOV     L,A
        MOV     A,D
        SBB     H
        MOV     H,A                     ; HL = the counts since the last look
        PUSH    H
        LDA     MONAX + MSIZE * N + M_T1
        MOV     C,A                     ; C = the last look's tick
        INR     A
        CMP     B
        JNZ     MV@@                    ; not the tick before: no second difference
        LDA     MONAX + MSIZE * N + M_T2
        INR     A
        CMP     C
        JNZ     MV@@                    ; ... nor was the look before that
        PUSH    D
        XCHG                            ; DE = this tick's counts
        LHLD    MONAX + MSIZE * N + M_D1 ; HL = the tick before's
        MOV     A,E
        SUB     L
        MOV     E,A
        MOV     A,D
        SBB     H
        MOV     D,A                     ; DE = their change
        JP      MP@@
        XRA     A
        SUB     E
        MOV     E,A
        MVI     A,0
        SBB     D
        MOV     D,A                     ; |change|
MP@@:   MVI     A,LOW MAXDD&N
        SUB     E
        MVI     A,HIGH MAXDD&N
        SBB     D
        POP     D
        JC      MG@@                    ; beyond the bound
MV@@:   POP     H                       ; HL = the counts since the last look
        SHLD    MONAX + MSIZE * N + M_D1
        XCHG
        SHLD    MONAX + MSIZE * N + M_C1
        MOV     A,C
        STA     MONAX + MSIZE * N + M_T2
        MOV     A,B
        STA     MONAX + MSIZE * N + M_T1
        MOV     A,D                     ; (DE: the counts since the last look)
        ORA     E
        JNZ     MC@@                    ; it counted: not stalled
        LHLD    DP_AXIS + AX_SIZE * N + AX_FERR
        MOV     A,H
        ORA     A
        JP      MF@@
        NEGHL                           ; HL = |e|
MF@@:   MOV     A,H
        ORA     A
        JNZ     MS@@                    ; |e| >= 256
        MOV     A,L
        CPI     0FFH
        JC      MC@@
MS@@:   LDA     MONAX + MSIZE * N + M_NOCNT
        INR     A
        STA     MONAX + MSIZE * N + M_NOCNT
        CPI     NOCOUNT_LOOKS
        JNC     MN@@
        JMP     MT@@
MG@@:   POP     H
        JMP     MJ@@
MC@@:   XRA     A
        STA     MONAX + MSIZE * N + M_NOCNT
MT@@:   LDA     MONAX + MSIZE * N + M_SATF
        ORA     A
        JZ      MQ@@
        XRA     A
        STA     MONAX + MSIZE * N + M_SATF
        LDA     MONAX + MSIZE * N + M_SAT
        INR     A
        STA     MONAX + MSIZE * N + M_SAT
        CPI     SAT_LOOKS
        JNC     MD@@
        JMP     X
MQ@@:   STA     MONAX + MSIZE * N + M_SAT   ; (A = 0)
        JMP     X
MZ@@:   XRA     A
        STA     MONAX + MSIZE * N + M_NOCNT
        STA     MONAX + MSIZE * N + M_SAT
        STA     MONAX + MSIZE * N + M_SATF
        STA     MONAX + MSIZE * N + M_JUMPF
        LHLD    RAMAX + RSIZE * N + R_COUNT
        SHLD    MONAX + MSIZE * N + M_C1
        LDA     DP_TICKS
        ADI     128                     ; (no look counts as the tick before)
        STA     MONAX + MSIZE * N + M_T1
        STA     MONAX + MSIZE * N + M_T2
        JMP     X
MA@@:   MVI     B,FAULT_AMP + N + 1
        JMP     MK@@
MJ@@:   MVI     B,FAULT_ENCODER + N + 1
        JMP     MK@@
MN@@:   MVI     B,FAULT_NO_COUNTS + N + 1
        JMP     MK@@
MD@@:   MVI     B,FAULT_SATURATED + N + 1
MK@@:   DI                              ; (TICK must not run the axes meanwhile)
        MOV     A,B
        CALL    FAULTC
        EI
        JMP     X
MW@@:
        ENDM

; The main board's heartbeat (DP_HEART, its 10 ms tick count): while any
; axis is under control it must move within SILENT_PASSES passes, else the
; 8086 has stopped feeding the loop -- a fault (kind 8, no axis to blame).
HEART   MACRO
        LDA     DP_HEART
        MOV     C,A
        LDA     DP_SERVO
        ORA     A
        JZ      HN@@
        LDA     M_HEART
        CMP     C
        JNZ     HN@@
        LDA     M_SILENT
        INR     A
        STA     M_SILENT
        CPI     SILENT_PASSES
        JC      HX@@
        DI
        MVI     A,FAULT_MAIN_SILENT
        CALL    FAULTC
        EI
HN@@:   MOV     A,C
        STA     M_HEART
        XRA     A
        STA     M_SILENT
HX@@:
        ENDM
