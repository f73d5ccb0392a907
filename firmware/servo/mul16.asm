; MUL16 -- HL = BC x DE, the low 16 bits of the product (unsigned, or
; two's complement: the low half does not depend on the signs).
; Shift and add, multiplier bits from the top.  Uses A; BC kept; DE lost.
;
; T-states (8085A data sheet), k = number of 1 bits in DE:
;   10 + 7 + 16 x 52 + 7k - 3 + 10 = 856 + 7k, and CALL 18 on top.

MUL16:  LXI     H,0             ; 10
        MVI     A,16            ;  7
MUL16L: DAD     H               ; 10  product <<= 1
        XCHG                    ;  4
        DAD     H               ; 10  multiplier <<= 1, its top bit to CY
        XCHG                    ;  4
        JNC     MUL16S          ;  7/10
        DAD     B               ; 10  add the multiplicand
MUL16S: DCR     A               ;  4
        JNZ     MUL16L          ;  7/10
        RET                     ; 10
