! serial.s -- the main board's two serial links in 8086 assembly: the
! operator console (8251A at 80h, IRQ1) and the teach pendant (8251A at
! 84h, IRQ2): their receive interrupts and rings, flow control, and the
! console's output and line wait.  (Split from io.s.)
!
! C calling convention of bcc: arguments on the stack (first at [bp+4]),
! result in AX, SI/DI/BP preserved, caller pops.

include board.inc

CON_RING = 64			! console receive ring, a power of two
PND_RING = 16			! the pendant's: a few key events
TXRDY = 0x01
RXRDY = 0x02
ERRBITS = 0x38			! PE | OE | FE
FE = 0x20
USART_CMD = 0x37		! RTS, error reset, RxE, DTR, TxEN
RTS = 0x20

.text
export _con_putc
export _con_getc
export _con_poll
export _int_console
export _int_pendant
export _pnd_poll

! void con_putc(int c): wait for the transmit buffer, send one character.
_con_putc:
	push	bp
	mov	bp,sp
putc1:
	in	al,CON_STAT
	test	al,#TXRDY
	jz	putc1
	mov	al,4[bp]
	out	CON_DATA,al
	pop	bp
	ret

! The two USARTs' receivers (console, pendant) work alike: the interrupt
! puts each character into a ring (a power of two long), or counts it as
! lost; the poll takes the next one out.  One macro each, for both:
!   RX_ISR(prefix, status port, data port, ring size)
!   RX_POLL(prefix, ring size, status port)
!   RTS_AGAIN(prefix, ring size, status port): the subroutine prefix_rts that
!   both the poll and con_abort call once they have taken from the ring
! with the data _prefix_rxbuf, _prefix_head, _prefix_tail, _prefix_errors,
! _prefix_rtsoff.  Flow control as the link has it: the 8251A's RTS
! (command bit 5) goes off when the ring is three quarters full and on
! again when it is down to a quarter; the far end sends only while it is on.
macro RX_ISR
	push	ax
	push	bx
	push	ds
	mov	ax,#DATA_SEG
	mov	ds,ax
	in	al,?2
	test	al,#ERRBITS
	jz	?1_noerr
	inc	word ptr [_?1_errors]
	mov	ah,al
	mov	al,#USART_CMD		! error reset
	out	?2,al
	test	ah,#FE
	jz	?1_keep
	in	al,?3			! no stop bit: noise, not a character -- dropped
	jmp	?1_eoi
?1_keep:
	in	al,?2
?1_noerr:
	test	al,#RXRDY
	jz	?1_eoi
	in	al,?3
	mov	bl,[_?1_head]
	xor	bh,bh
	mov	ah,bl
	inc	ah
	and	ah,#?4-1
	cmp	ah,[_?1_tail]
	je	?1_full
	mov	_?1_rxbuf[bx],al
	mov	[_?1_head],ah
	sub	ah,[_?1_tail]		! flow control: three quarters full, RTS off
	and	ah,#?4-1
	cmp	ah,#?4-?4/4
	jb	?1_eoi
	mov	al,#USART_CMD-RTS
	out	?2,al
	mov	byte ptr [_?1_rtsoff],#1
	jmp	?1_eoi
?1_full:
	inc	word ptr [_?1_errors]
?1_eoi:
	mov	al,#PIC_EOI
	out	PIC_CMD,al
	pop	ds
	pop	bx
	pop	ax
	iret
mend

macro RX_POLL
	cli
	mov	bl,[_?1_tail]
	cmp	bl,[_?1_head]
	je	?1_none
	xor	bh,bh
	mov	al,_?1_rxbuf[bx]
	xor	ah,ah
	inc	bl
	and	bl,#?2-1
	mov	[_?1_tail],bl
	cmp	byte ptr [_?1_rtsoff],#0
	je	?1_took
	call	?1_rts
?1_took:
	sti
	ret
?1_none:
	mov	ax,#-1
	sti
	ret
mend

! Flow control: with RTS off and the ring (its tail in BL, interrupts off)
! down to a quarter full again, RTS on.  AX is kept.
macro RTS_AGAIN
?1_rts:
	mov	bh,[_?1_head]
	sub	bh,bl
	and	bh,#?2-1
	cmp	bh,#?2/4
	ja	?1_rtsdone
	push	ax
	mov	al,#USART_CMD
	out	?3,al
	pop	ax
	mov	byte ptr [_?1_rtsoff],#0
?1_rtsdone:
	ret
mend

! int con_poll(void): the next character from the console, or -1 if none.
_con_poll:
	RX_POLL(con,CON_RING,CON_STAT)

! int con_abort(void): 1 if Ctrl-C (03h) or ESC (1Bh) waits in the console's
! ring -- taken, with what was typed before it; else 0, the ring left as
! it is (type-ahead during a RUN waits for the next prompt).
export _con_abort
_con_abort:
	cli
	mov	bl,[_con_tail]
abort_scan:
	cmp	bl,[_con_head]
	je	abort_none
	xor	bh,bh
	mov	al,_con_rxbuf[bx]
	inc	bl
	and	bl,#CON_RING-1
	cmp	al,#0x03
	je	abort_found
	cmp	al,#0x1B
	jne	abort_scan
abort_found:
	mov	[_con_tail],bl
	mov	ax,#1
	cmp	byte ptr [_con_rtsoff],#0
	je	abort_ret
	call	con_rts
abort_ret:
	sti
	ret
abort_none:
	xor	ax,ax
	sti
	ret

	RTS_AGAIN(con,CON_RING,CON_STAT)

! int pnd_poll(void): the next byte from the teach pendant, or -1 if none.
_pnd_poll:
	RX_POLL(pnd,PND_RING,PND_STAT)
	RTS_AGAIN(pnd,PND_RING,PND_STAT)

! int con_getc(void): block until a character arrives.  While it sleeps,
! con_wait is 1: the host's console script types its next line then.
_con_getc:
	call	_con_poll
	cmp	ax,#-1
	jne	getc_done
	mov	ax,[_con_idle]		! while it waits: the firmware's hook (C; it
	test	ax,ax			! may use AX-DX, as a call from C may)
	jz	getc_sleep
	call	ax
getc_sleep:
	cli
	mov	bl,[_con_tail]
	cmp	bl,[_con_head]
	jne	getc_again
	mov	byte ptr [_con_wait],#1
	sti
	hlt
getc_again:
	sti
	jmp	_con_getc
getc_done:
	mov	byte ptr [_con_wait],#0
	ret

! IRQ1: a character from the console.
_int_console:
	RX_ISR(con,CON_STAT,CON_DATA,CON_RING)

! IRQ2: a byte from the teach pendant (docs/pendant.md).
_int_pendant:
	RX_ISR(pnd,PND_STAT,PND_DATA,PND_RING)

.data
export _con_wait
export _con_idle
_con_wait:	.byte 0

.bss
export _con_rxbuf
export _con_head
export _con_tail
export _con_errors
export _pnd_errors
_con_idle:	.blkw 1		! void (*)(void): called whenever con_getc waits
_con_rxbuf:	.blkb CON_RING
_con_head:	.blkb 1
_con_tail:	.blkb 1
_con_errors:	.blkw 1
_pnd_rxbuf:	.blkb PND_RING
_pnd_head:	.blkb 1
_pnd_tail:	.blkb 1
_pnd_errors:	.blkw 1
_con_rtsoff:	.blkb 1
_pnd_rtsoff:	.blkb 1
