; servo.asm -- the servo board's EPROM (8085A), assembled by tools/asm85.py.
;
; Every 2 ms the 8155 timer raises RST 7.5 and TICK runs the servo loop:
; for each of J1, J2, Z and J4 it reads the encoder (extending the 16-bit
; counter to 32 bits in dual-port RAM), and, for an axis the main board has
; put under closed-loop control (DP_SERVO), computes
;     out = P + I - D + bias        (DAC least significant bits, +-2047)
;     P = Kp x e / 8      e = setpoint - count, clamped to +-255, Kp 0..127
;     D = Kd x v / 2      v = counts moved since the last tick, clamped to +-255, Kd 0..127
;     I = integral / 256  integral += e x 2^(8-Ki) each tick while |e| < 128,
;                         within +-127 x 256 (Ki 1..8; 0: no integral action)
; and writes the 12-bit DAC.  A following error beyond DP_FLIMIT switches
; every amplifier off, reports the axis in DP_FAULT and raises IRQ3.
; The doorbell (RST 6.5) answers the main board's commands.
; Layout of the dual-port RAM: docs/dpram.md.  Multiplies use a table of
; quarter squares (ab = Q(a+b) - Q(|a-b|), Q(n) = n*n/4), built at reset.

        INCLUDE 'servo.inc'

RAMAX   EQU     2800H           ; per axis, 16 bytes: +0 last count, +2 integral
A16     EQU     2840H           ; 16 x the axis being updated
SMASK   EQU     2841H           ; DP_SERVO, shifted right once per axis
EMAG    EQU     2842H           ; |e| clamped to 255
ESGN    EQU     2843H           ; e's sign (80h: negative)
VSGN    EQU     2844H           ; v's sign
PTERM   EQU     2846H           ; P - D, signed
STACK   EQU     2C00H           ; grows down from here
QL      EQU     2C00H           ; Q(n) low bytes, n = 0..511 (two pages)
QH      EQU     2E00H           ; Q(n) high bytes
NAXES   EQU     4
FLIMIT0 EQU     4000            ; the default following-error limit, counts
ARHL    EQU     10H             ; the undocumented 8085 ARHL: HL >>= 1, arithmetic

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
        LXI     H,FLIMIT0
        SHLD    DP_FLIMIT
        ; The counts now are where the arm stands: no jump on the first tick.
        LXI     H,SERVO_IO
        LXI     D,RAMAX
        MVI     C,NAXES
SEED:   MOV     A,M                     ; low byte: latches
        STAX    D
        INX     H
        INX     D
        MOV     A,M
        STAX    D
        MOV     A,L
        ADI     15
        MOV     L,A
        MOV     A,E
        ADI     15
        MOV     E,A
        DCR     C
        JNZ     SEED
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
        JMP     IDLE

; RST 7.5: the servo loop, every 2 ms.
TICK:   PUSH    PSW
        PUSH    B
        PUSH    D
        PUSH    H
        LHLD    DP_TICKS
        INX     H
        SHLD    DP_TICKS
        LDA     DP_SERVO
        STA     SMASK
        XRA     A
TLOOP:  STA     A16
        CALL    AXIS
        LDA     A16
        ADI     16
        CPI     NAXES * 16
        JNZ     TLOOP
TICKX:  POP     H
        POP     D
        POP     B
        POP     PSW
        EI
        RET

; One axis' update: the axis' servo I/O slot, its RAM and its dual-port
; RAM block all sit at 16 x axis within their pages (A16).
AXIS:   LDA     A16
        MOV     L,A
        MVI     H,HIGH SERVO_IO
        MOV     E,M                     ; encoder low byte: latches the count
        INR     L
        MOV     D,M                     ; DE = the count now
        MVI     H,HIGH RAMAX
        DCR     L                       ; RAMAX + A16: the last count
        MOV     A,E
        SUB     M
        MOV     C,A
        MOV     M,E
        INR     L
        MOV     A,D
        SBB     M
        MOV     B,A                     ; BC = v, the counts moved this tick
        MOV     M,D
        ; e = setpoint - count: 16 bits, so it survives the counter's wrap
        MOV     A,L
        ADI     LOW DP_AXIS + AX_SETPT - 1
        MOV     L,A
        MVI     H,HIGH DP_AXIS
        MOV     A,M
        SUB     E
        MOV     E,A
        INR     L
        MOV     A,M
        SBB     D
        MOV     D,A                     ; DE = e
        INR     L                       ; AX_ACTUAL += v, sign-extended to 32 bits
        PUSH    D
        MOV     A,B
        RAL
        SBB     A
        MOV     D,A                     ; v's sign byte
        MOV     A,M
        ADD     C
        MOV     M,A
        INR     L
        MOV     A,M
        ADC     B
        MOV     M,A
        INR     L
        MOV     A,M
        ADC     D
        MOV     M,A
        INR     L
        MOV     A,M
        ADC     D
        MOV     M,A
        INR     L
        POP     D
        MOV     M,E                     ; AX_FERR = e
        INR     L
        MOV     M,D
        INR     L                       ; HL = AX_KP
        ; under closed-loop control?
        LDA     SMASK
        RAR
        STA     SMASK
        JNC     AXOFF
        PUSH    B                       ; v, for the D term
        ; |e| clamped to 255 (A), its sign (C); beyond DP_FLIMIT: a fault
        MOV     A,D
        ORA     A
        JM      ENEG
        JNZ     EBIG                    ; e >= 256
        MOV     A,E
        MVI     C,0
        JMP     EOK
ENEG:   INR     A
        JNZ     EBIG                    ; e < -256
        XRA     A
        SUB     E
        JZ      EBIG                    ; e = -256
        MVI     C,80H
        JMP     EOK
EBIG:   MVI     C,0
        MOV     A,D
        ORA     A
        JP      EB1
        XRA     A
        SUB     E
        MOV     E,A
        MVI     A,0
        SBB     D
        MOV     D,A                     ; DE = |e|
        MVI     C,80H
EB1:    PUSH    H
        LHLD    DP_FLIMIT
        MOV     A,L
        SUB     E
        MOV     A,H
        SBB     D
        POP     H
        JC      AXFLT
        MVI     A,255
EOK:    STA     EMAG
        MOV     B,A
        MOV     A,C
        STA     ESGN
        ; P = Kp x |e| / 8
        MOV     A,M                     ; Kp
        INR     L
        PUSH    H                       ; -> AX_KD
        CALL    MUL8                    ; DE = Kp x |e|
        XCHG
        DB      ARHL, ARHL, ARHL
        LDA     ESGN
        ORA     A
        CM      NEG16
        SHLD    PTERM
        POP     H                       ; AX_KD
        POP     B                       ; v
        ; D = Kd x |v| / 2, v clamped to +-255
        MOV     A,B
        ORA     A
        JM      VNEG
        MVI     A,0FFH
        JNZ     VOK0                    ; v >= 256
        MOV     A,C
VOK0:   MVI     C,0
        JMP     VOK
VNEG:   INR     A
        MVI     A,0FFH
        JNZ     VOK1                    ; v < -256
        XRA     A
        SUB     C
        JNZ     VOK1
        MVI     A,0FFH
VOK1:   MVI     C,80H
VOK:    MOV     B,A
        MOV     A,C
        STA     VSGN
        MOV     A,M                     ; Kd
        INR     L
        PUSH    H                       ; -> AX_KI
        CALL    MUL8                    ; DE = Kd x |v|
        XCHG
        DB      ARHL
        LDA     VSGN
        ORA     A
        JM      DNEG                    ; v < 0: -D is positive
        CALL    NEG16
DNEG:   XCHG
        LHLD    PTERM
        DAD     D
        SHLD    PTERM                   ; P - D
        POP     H                       ; AX_KI
        PUSH    H
        ; the integral, kept scaled by 2^(8 - Ki) so that I is its high byte:
        ; += e << (8 - Ki) while |e| < 128 (no wind-up on big moves)
        LDA     A16
        ADI     2
        MOV     L,A
        MVI     H,HIGH RAMAX
        MOV     E,M
        INR     L
        MOV     D,M                     ; DE = integral
        LDA     EMAG
        CPI     128
        JNC     INOUP
        MOV     C,A
        MVI     B,0
        LDA     ESGN
        ORA     A
        JP      IPOS
        XRA     A
        SUB     C
        MOV     C,A
        MVI     B,0FFH                  ; BC = e
IPOS:   XTHL                            ; HL = AX_KI, the integral's address on the stack
        MOV     A,M                     ; Ki
        XTHL
        ORA     A
        JZ      INOUP                   ; Ki = 0: no integral action
        PUSH    H
        MOV     H,B
        MOV     L,C
ISCALE: CPI     8
        JNC     ISDONE
        DAD     H                       ; e << (8 - Ki)
        INR     A
        JMP     ISCALE
ISDONE: DAD     D                       ; integral + scaled e
        MOV     A,H                     ; within +-7F00h: I = +-127 DAC steps
        ORA     A
        JM      ICN
        CPI     7FH
        JC      ISTO
        LXI     H,7F00H
        JMP     ISTO
ICN:    CPI     81H
        JNC     ISTO
        LXI     H,8100H
ISTO:   XCHG                            ; DE = integral
        POP     H
        MOV     M,D
        DCR     L
        MOV     M,E
INOUP:  POP     H                       ; AX_KI
        MOV     A,M
        ORA     A
        MOV     A,D                     ; I = the integral's high byte, signed
        JNZ     IHAVE
        XRA     A
IHAVE:  MOV     E,A
        RAL
        SBB     A
        MOV     D,A                     ; DE = I
        INR     L
        MOV     A,M                     ; bias (AX_BIAS)
        MOV     L,A
        RAL
        SBB     A
        MOV     H,A
        DAD     H
        DAD     H                       ; bias x 4
        DAD     D
        XCHG
        LHLD    PTERM
        DAD     D                       ; HL = out = P - D + I + bias, DAC steps
        ; within +-2047, then offset binary to the DAC
        MOV     A,H
        ORA     A
        JM      OUTN
        CPI     08H
        JC      OUTOK
        LXI     H,07FFH
        JMP     OUTOK
OUTN:   CPI     0F8H
        JNC     OUTOK
        LXI     H,0F801H
OUTOK:  MOV     A,H
        ADI     08H
        ANI     0FH
        MOV     D,A
        MOV     E,L
        LDA     A16
        ADI     2
        MOV     L,A
        MVI     H,HIGH SERVO_IO
        MOV     M,E                     ; DAC low
        INR     L
        MOV     M,D                     ; DAC high: converts
        INR     L
        INR     L
        MVI     M,03H                   ; amplifier on, brake released
        RET

; Not under control: 0 V, amplifier off (the Z brake holds), integral cleared.
AXOFF:  LDA     A16
        ADI     2
        MOV     L,A
        MVI     H,HIGH SERVO_IO
        MVI     M,00H
        INR     L
        MVI     M,08H                   ; 800h: 0 V
        INR     L
        INR     L
        MVI     M,00H
        MVI     H,HIGH RAMAX            ; the integral, at RAMAX + A16 + 2
        MOV     A,L
        SUI     3
        MOV     L,A
        XRA     A
        MOV     M,A
        INR     L
        MOV     M,A
        RET

; A following-error fault: every amplifier off, the axis reported, IRQ3.
AXFLT:  POP     B
        CALL    AMPOFF
        XRA     A
        STA     DP_SERVO
        STA     SMASK                   ; the other axes go off this tick too
        LDA     A16
        RRC
        RRC
        RRC
        RRC
        ADI     11H
        STA     DP_FAULT
        STA     SIO_IRQ_MAIN
        RET

; HL = -HL
NEG16:  MOV     A,L
        CMA
        MOV     L,A
        MOV     A,H
        CMA
        MOV     H,A
        INX     H
        RET

; MUL8 -- DE = A x B (unsigned), by quarter squares.  Uses A, C, H, L.
MUL8:   MOV     C,A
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
        JNC     MUL8P
        CMA
        INR     A                       ; |a-b|
MUL8P:  MOV     L,A
        MVI     H,HIGH QL
        MOV     A,E
        SUB     M
        MOV     E,A
        MVI     H,HIGH QH
        MOV     A,D
        SBB     M
        MOV     D,A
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

; Every axis: amplifier disabled, brake applied.
AMPOFF: XRA     A
        STA     SERVO_IO+05H
        STA     SERVO_IO+15H
        STA     SERVO_IO+25H
        STA     SERVO_IO+35H
        STA     SERVO_IO+45H
        RET

        END
