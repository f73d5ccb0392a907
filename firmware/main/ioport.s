! ioport.s -- port access and the dual-port RAM's access for C, in 8086
! assembly (as the paper did).  Leaf routines with no data of their own:
! linked into both EPROM banks (firmware/Makefile's BOTH_MODS), so that
! MCOM-30 in bank 2 reaches them by a near call, not a gate.
!
! C calling convention of bcc: arguments on the stack (first at [bp+4]),
! result in AX, SI/DI/BP preserved, caller pops.

include board.inc

.text
export _inb
export _outb
export _dp_peek
export _dp_poke
export _dp_peekw
export _dp_pokew
export _dp_copy
export _servo_ring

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
