; servo.asm -- the servo board's EPROM (8085A), assembled by tools/asm85.py.
;
; This first servo firmware is the board's heartbeat and its link to the
; main board: the 8155 timer raises RST 7.5 every 2 ms (6144 T-states) and
; the tick is counted in dual-port RAM; the main board's doorbell (RST 6.5)
; is answered in dual-port RAM, then the main board is told with IRQ3.
; The servo loop proper (encoders, PID, DACs) comes with the motion issue.

        INCLUDE 'servo.inc'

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
START:  LXI     SP,STACK85
        LXI     H,0
        SHLD    DP_TICKS
        XRA     A
        STA     DP_REPLY
        CALL    AMPOFF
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

; RST 7.5: one more 2 ms tick.
TICK:   PUSH    PSW
        PUSH    H
        LHLD    DP_TICKS
        INX     H
        SHLD    DP_TICKS
        POP     H
        POP     PSW
        EI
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
