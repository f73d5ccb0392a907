; servo_test.asm -- the servo board's self-test (servo.asm INCLUDEs it
; where its code goes).

; The self-test (CMD_TEST, docs/faults.md), in the foreground: the EPROM's
; 8 KB must add to 0; the free RAM must hold 55h and AAh in every byte.
; Only with no axis under control (it holds the foreground up ~100 ms):
; else the answer is FFh, busy.  DP_REPLY_DATA: bit 0 the EPROM failed,
; bit 1 the RAM; then the EPROM's sum.
SELFT:  XRA     A
        STA     TESTREQ
        LDA     DP_SERVO
        ORA     A
        MVI     A,0FFH
        JNZ     STDONE
        LXI     H,0                     ; the EPROM, 0000h-1FFFh, four bytes a turn
        LXI     D,2000H / 4             ; (about 17 T-states a byte: 45 ms)
        XRA     A
STSUM:  ADD     M
        INX     H
        ADD     M
        INX     H
        ADD     M
        INX     H
        ADD     M
        INX     H
        DCX     D
        MOV     B,A
        MOV     A,D
        ORA     E
        MOV     A,B
        JNZ     STSUM
        STA     DP_REPLY_DATA + 1
        ORA     A
        MVI     C,0
        JZ      STRAM
        INR     C                       ; bit 0: the EPROM
STRAM:  LXI     H,RAMFREE
        LXI     D,RAMFREEN
STR1:   MVI     M,55H
        MOV     A,M
        CPI     55H
        JNZ     STBAD
        MVI     M,0AAH
        MOV     A,M
        CPI     0AAH
        JNZ     STBAD
        MVI     M,0
        INX     H
        DCX     D
        MOV     A,D
        ORA     E
        JNZ     STR1
        JMP     STOK
STBAD:  MOV     A,C
        ORI     2                       ; bit 1: the RAM
        MOV     C,A
STOK:   MOV     A,C
STDONE: STA     DP_REPLY_DATA
        MVI     A,CMD_TEST + REPLY_DONE
        STA     DP_REPLY
        STA     SIO_IRQ_MAIN            ; tell the main board (IRQ3)
        RET
