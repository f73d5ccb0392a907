; servo_tick.asm -- TICK, the 2 ms servo loop on RST 7.5, and its macros
; (servo.asm INCLUDEs it where the tick's code goes).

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

; (NEGHL, HL = -HL inline: servo_fg.asm's macros)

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
        LDA     RAMAX + RSIZE * N + R_COUNT + 1     ; (the last tick's count, high byte)
        LHLD    SERVO_IO + SIO_SLOT * N + SIO_ENC_LO       ; the count: LHLD reads the low byte (which
        SHLD    RAMAX + RSIZE * N + R_COUNT ; latches the counter) before the high
        SUB     H                       ; a jump?  The high bytes of two counts less than
        ADI     2                       ; 512 apart are within 2 of each other; no motor
        CPI     5                       ; at full speed moves that far in a tick
        JNC     JU@@                    ; (marked for the monitor: M_JUMPF)
JR@@:   XCHG                            ; DE = the count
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
        STA     MONAX + MSIZE * N + M_SATF ; (clamped: the saturation monitor's mark, A > 0)
        JMP     OK@@
ON@@:   CPI     HIGH (DAC_MIN - 1)
        JNC     OK@@
        LXI     H,DAC_MIN
        STA     MONAX + MSIZE * N + M_SATF
OK@@:   MOV     A,L
        STA     SERVO_IO + SIO_SLOT * N + SIO_DAC_LO   ; DAC low
        MOV     A,H
        ADI     DAC_ZERO_HI             ; offset binary
        ANI     0FH
        STA     SERVO_IO + SIO_SLOT * N + SIO_DAC_HI   ; DAC high: converts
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
        JMP     NX@@
JU@@:   MVI     A,1
        STA     MONAX + MSIZE * N + M_JUMPF
        JMP     JR@@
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

