! mlibmath.s -- MLIB-C's inner loops in 8086 assembly (mlib.h): bcc's long
! arithmetic goes through helper calls, ten times slower in a 20-step loop.
!
! C calling convention of bcc: arguments on the stack (first at [bp+4]),
! result in AX (a long in DX:AX), SI/DI/BP preserved, caller pops.

include board.inc

.text
export _isqrt32
export _frac20
export _mulfrac

! unsigned long isqrt32(unsigned long n): the square root, rounded to the
! nearest.  Bit by bit: root in DI:SI, the remainder in DX:AX, the trial
! bit in CX:BX, root + bit in sq_t.  bcc returns a long in DX:AX.
_isqrt32:
	push	bp
	mov	bp,sp
	push	si
	push	di
	mov	ax,4[bp]
	mov	dx,6[bp]
	xor	si,si
	xor	di,di
	xor	bx,bx
	mov	cx,#0x4000		! bit = 40000000h
sq_top:					! while bit > n: bit >>= 2
	cmp	cx,dx
	ja	sq_shift
	jb	sq_loop
	cmp	bx,ax
	jbe	sq_loop
sq_shift:
	shr	cx,1
	rcr	bx,1
	shr	cx,1
	rcr	bx,1
	mov	bp,cx
	or	bp,bx
	jnz	sq_top
	jmp	sq_done
sq_loop:
	mov	bp,cx
	or	bp,bx
	jz	sq_done
	mov	bp,si			! t = root + bit
	add	bp,bx
	mov	[sq_t_lo],bp
	mov	bp,di
	adc	bp,cx
	mov	[sq_t_hi],bp
	cmp	dx,[sq_t_hi]		! n >= t ?
	ja	sq_take
	jb	sq_skip
	cmp	ax,[sq_t_lo]
	jb	sq_skip
sq_take:
	sub	ax,[sq_t_lo]		! n -= t
	sbb	dx,[sq_t_hi]
	shr	di,1			! root = root/2 + bit
	rcr	si,1
	add	si,bx
	adc	di,cx
	jmp	sq_next
sq_skip:
	shr	di,1			! root /= 2
	rcr	si,1
sq_next:
	shr	cx,1			! bit >>= 2
	rcr	bx,1
	shr	cx,1
	rcr	bx,1
	jmp	sq_loop
sq_done:				! n > root: round up
	cmp	dx,di
	ja	sq_up
	jb	sq_out
	cmp	ax,si
	jbe	sq_out
sq_up:
	add	si,#1
	adc	di,#0
sq_out:
	mov	ax,si
	mov	dx,di
	pop	di
	pop	si
	pop	bp
	ret

! unsigned long frac20(unsigned long num, unsigned long den): num / den
! with 20 fractional bits, for num <= den < 40000000h.  Shift and subtract:
! the remainder in DX:AX, den in CX:BX, the quotient in DI:SI.
_frac20:
	push	bp
	mov	bp,sp
	push	si
	push	di
	mov	ax,4[bp]
	mov	dx,6[bp]
	mov	bx,8[bp]
	mov	cx,10[bp]
	xor	si,si
	xor	di,di
	mov	bp,#20
fr_loop:
	shl	ax,1			! rem <<= 1
	rcl	dx,1
	shl	si,1			! q <<= 1
	rcl	di,1
	cmp	dx,cx			! rem >= den ?
	ja	fr_sub
	jb	fr_next
	cmp	ax,bx
	jb	fr_next
fr_sub:
	sub	ax,bx
	sbb	dx,cx
	or	si,#1
fr_next:
	dec	bp
	jnz	fr_loop
	mov	ax,si
	mov	dx,di
	pop	di
	pop	si
	pop	bp
	ret

! long mulfrac(long d, unsigned f): d x f / 65536 (truncated towards 0),
! d signed.  Two MULs: the high word's product plus the low word's carry.
_mulfrac:
	push	bp
	mov	bp,sp
	push	si
	push	di
	mov	ax,4[bp]
	mov	dx,6[bp]
	mov	cx,8[bp]
	xor	si,si
	test	dx,dx
	jns	mf_pos
	not	ax			! |d|
	not	dx
	add	ax,#1
	adc	dx,#0
	inc	si
mf_pos:
	mov	bx,dx			! the high word
	mul	cx			! DX:AX = low x f
	mov	di,dx			! its bits 16-31
	mov	ax,bx
	mul	cx			! DX:AX = high x f
	add	ax,di
	adc	dx,#0			! (high x f) + (low x f) / 65536
	test	si,si
	jz	mf_out
	not	ax
	not	dx
	add	ax,#1
	adc	dx,#0
mf_out:
	pop	di
	pop	si
	pop	bp
	ret


.bss
sq_t_lo:	.blkw 1
sq_t_hi:	.blkw 1
