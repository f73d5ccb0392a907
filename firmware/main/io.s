! io.s -- the main board's I/O in 8086 assembly (as the paper did): port
! access for C, the interrupt handlers, the console driver and the
! dual-port RAM's access.  MLIB-C's maths: mlibmath.s.
!
! C calling convention of bcc: arguments on the stack (first at [bp+4]),
! result in AX, SI/DI/BP preserved, caller pops.

include board.inc

CON_RING = 64			! console receive ring, a power of two
PND_RING = 16			! the pendant's: a few key events
TXRDY = 0x01
RXRDY = 0x02
ERRBITS = 0x38			! PE | OE | FE
USART_CMD = 0x37		! RTS, error reset, RxE, DTR, TxEN
RTS = 0x20

.text
export _inb
export _outb
export _irq_enable
export _irq_disable
export _irq_wait
export _con_putc
export _con_getc
export _con_poll
export _int_tick
export _int_console
export _int_pendant
export _pnd_poll
export _int_irq_other
export _int_servo
export _dp_peek
export _dp_poke
export _servo_ring
import _servo_tick
export _dp_peekw
export _dp_pokew
export _dp_copy
export _int_ignore
export _trap_divide
export _trap_step
export _trap_nmi
export _trap_break
export _trap_overflow

! int inb(int port)
_inb:
	push	bp
	mov	bp,sp
	mov	dx,4[bp]
	in	al,dx
	xor	ah,ah
	pop	bp
	ret

! void outb(int port, int value)
_outb:
	push	bp
	mov	bp,sp
	mov	dx,4[bp]
	mov	al,6[bp]
	out	dx,al
	pop	bp
	ret

_irq_enable:
	sti
	ret

_irq_disable:
	cli
	ret

! void irq_wait(void): sleep until the next interrupt (STI's shadow makes
! STI; HLT atomic, so a request cannot slip in between).
_irq_wait:
	sti
	hlt
	ret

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
	mov	al,#USART_CMD		! error reset
	out	?2,al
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
	cmp	byte ptr [_?1_rtsoff],#0	! flow control: a quarter full again, RTS on
	je	?1_took
	mov	bh,[_?1_head]
	sub	bh,bl
	and	bh,#?2-1
	cmp	bh,#?2/4
	ja	?1_took
	push	ax
	mov	al,#USART_CMD
	out	?3,al
	pop	ax
	mov	byte ptr [_?1_rtsoff],#0
?1_took:
	sti
	ret
?1_none:
	mov	ax,#-1
	sti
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
	sti
	cmp	byte ptr [_con_rtsoff],#0
	je	abort_ret
	mov	al,#USART_CMD		! (the ring has room again)
	out	CON_STAT,al
	mov	byte ptr [_con_rtsoff],#0
	mov	ax,#1
abort_ret:
	ret
abort_none:
	xor	ax,ax
	sti
	ret

! int pnd_poll(void): the next byte from the teach pendant, or -1 if none.
_pnd_poll:
	RX_POLL(pnd,PND_RING,PND_STAT)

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

! IRQ0: the 10 ms system tick.
_int_tick:
	push	ax
	push	ds
	mov	ax,#DATA_SEG
	mov	ds,ax
	add	word ptr [_ticks],#1
	adc	word ptr [_ticks+2],#0
	push	bx			! servo_tick is C: it may use these
	push	cx
	push	dx
	push	es
	push	ds			! small-model C: ES = DS
	pop	es
	call	_servo_tick		! the setpoint segments on to the servo board
	pop	es
	pop	dx
	pop	cx
	pop	bx
	mov	al,#PIC_EOI		! OCW2: non-specific EOI
	out	PIC_CMD,al
	pop	ds
	pop	ax
	iret

! IRQ1: a character from the console.
_int_console:
	RX_ISR(con,CON_STAT,CON_DATA,CON_RING)

! IRQ2: a byte from the teach pendant (docs/pendant.md).
_int_pendant:
	RX_ISR(pnd,PND_STAT,PND_DATA,PND_RING)

! int dp_peek(int offset): a byte of the dual-port RAM (at DPRAM_SEG:0).
_dp_peek:
	push	bp
	mov	bp,sp
	push	es
	mov	ax,#DPRAM_SEG
	mov	es,ax
	mov	bx,4[bp]
	seg	es
	mov	al,[bx]
	xor	ah,ah
	pop	es
	pop	bp
	ret

! void dp_poke(int offset, int value)
_dp_poke:
	push	bp
	mov	bp,sp
	push	es
	mov	ax,#DPRAM_SEG
	mov	es,ax
	mov	bx,4[bp]
	mov	al,6[bp]
	seg	es
	mov	[bx],al
	pop	es
	pop	bp
	ret

! unsigned dp_peekw(int offset): a 16-bit word of the dual-port RAM, in one
! access (so the other CPU cannot write between its bytes).
_dp_peekw:
	push	bp
	mov	bp,sp
	push	es
	mov	ax,#DPRAM_SEG
	mov	es,ax
	mov	bx,4[bp]
	seg	es
	mov	ax,[bx]
	pop	es
	pop	bp
	ret

! void dp_pokew(int offset, unsigned value)
_dp_pokew:
	push	bp
	mov	bp,sp
	push	es
	mov	ax,#DPRAM_SEG
	mov	es,ax
	mov	bx,4[bp]
	mov	ax,6[bp]
	seg	es
	mov	[bx],ax
	pop	es
	pop	bp
	ret

! void dp_copy(int offset, char *src, int n): n bytes from DS:src into the
! dual-port RAM at offset (a ring segment in one go).
_dp_copy:
	push	bp
	mov	bp,sp
	push	si
	push	di
	push	es
	mov	ax,#DPRAM_SEG
	mov	es,ax
	mov	di,4[bp]
	mov	si,6[bp]
	mov	cx,8[bp]
	cld
	rep
	movsb
	pop	es
	pop	di
	pop	si
	pop	bp
	ret

! void servo_ring(void): the doorbell, RST 6.5 on the servo board.
_servo_ring:
	out	DOORBELL,al
	ret

! IRQ4: the E-stop chain opened.  The brake at once (8255 PC1 low, a bit
! reset), and counted; the servo board switches its amplifiers off itself
! (TRAP), and MCOM-30 tells the operator (servo_fault).
export _int_estop
export _estop_irqs
_int_estop:
	push	ax
	push	ds
	mov	ax,#DATA_SEG
	mov	ds,ax
	mov	al,#PPI_BSR_BRAKE_ON
	out	PPI_CTRL,al
	inc	word ptr [_estop_irqs]
	mov	al,#PIC_EOI
	out	PIC_CMD,al
	pop	ds
	pop	ax
	iret

! IRQ3: the servo board has answered (or reports a fault).
_int_servo:
	push	ax
	push	ds
	mov	ax,#DATA_SEG
	mov	ds,ax
	inc	word ptr [_servo_irqs]
	mov	al,#PIC_EOI
	out	PIC_CMD,al
	pop	ds
	pop	ax
	iret

! IRQ5-7: not served; acknowledge so that lower levels are not blocked.
_int_irq_other:
	push	ax
	push	ds
	mov	ax,#DATA_SEG
	mov	ds,ax
	inc	word ptr [_irq_stray]
	mov	al,#PIC_EOI
	out	PIC_CMD,al
	pop	ds
	pop	ax
	iret

_int_ignore:
	iret

! The 8086's traps: remember which one, carry on.
_trap_divide:
	push	ax
	mov	al,#0
	jmp	trap
_trap_step:
	push	ax
	mov	al,#1
	jmp	trap
_trap_nmi:
	push	ax
	mov	al,#2
	jmp	trap
_trap_break:
	push	ax
	mov	al,#3
	jmp	trap
_trap_overflow:
	push	ax
	mov	al,#4
trap:
	push	ds
	push	ax
	mov	ax,#DATA_SEG
	mov	ds,ax
	pop	ax
	mov	[_trap_last],al
	inc	word ptr [_trap_count]
	pop	ds
	pop	ax
	iret

.data
export _con_wait
export _con_idle
_con_wait:	.byte 0

.bss
export _ticks
export _con_rxbuf
export _con_head
export _con_tail
export _con_errors
export _pnd_errors
export _irq_stray
export _servo_irqs
export _trap_last
export _trap_count
_ticks:		.blkw 2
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
_irq_stray:	.blkw 1
_servo_irqs:	.blkw 1
_trap_last:	.blkb 1
_trap_count:	.blkw 1
_estop_irqs:	.blkw 1
