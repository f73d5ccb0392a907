! io.s -- the main board's I/O in 8086 assembly (as the paper did): the
! interrupt handlers and their counts.  Port and dual-port RAM access for C:
! ioport.s.  The serial links (console, pendant): serial.s.  MLIB-C's
! maths: mlibmath.s.
!
! C calling convention of bcc: arguments on the stack (first at [bp+4]),
! result in AX, SI/DI/BP preserved, caller pops.

include board.inc


.text
export _irq_enable
export _irq_disable
export _irq_wait
export _int_tick
export _int_irq_other
export _int_servo
import _servo_tick
import _diag_tick
export _int_ignore
export _trap_divide
export _trap_step
export _trap_nmi
export _trap_break
export _trap_overflow
export _rom_sum
export _ram_test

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
	mov	al,#PIC_EOI		! OCW2: non-specific EOI
	out	PIC_CMD,al
	sti				! the monitors with interrupts on: they take up to a
	call	_diag_tick		! character's time, and the console must not overrun
	cli
	pop	es
	pop	dx
	pop	cx
	pop	bx
	pop	ds
	pop	ax
	iret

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
	push	ds
	mov	ax,#DATA_SEG
	mov	ds,ax
	inc	word ptr [_nmi_count]	! the RAM's parity error (revision B): DIAG stops the arm
	pop	ds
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

! unsigned rom_sum(unsigned seg, unsigned off, unsigned n): the n bytes
! (a multiple of 16) at seg:off added up, mod 256 -- DIAG's EPROM checksum,
! a piece a tick, and the self-test's.  Eight words a turn of the loop:
! LODSW and two byte adds, about 13 clocks a byte.
_rom_sum:
	push	bp
	mov	bp,sp
	push	si
	push	ds
	mov	ds,4[bp]
	mov	si,6[bp]
	mov	cx,8[bp]
	shr	cx,#1
	shr	cx,#1
	shr	cx,#1
	shr	cx,#1
	xor	bx,bx
	cld
romsum1:
	lodsw
	add	bl,al
	add	bl,ah
	lodsw
	add	bl,al
	add	bl,ah
	lodsw
	add	bl,al
	add	bl,ah
	lodsw
	add	bl,al
	add	bl,ah
	lodsw
	add	bl,al
	add	bl,ah
	lodsw
	add	bl,al
	add	bl,ah
	lodsw
	add	bl,al
	add	bl,ah
	lodsw
	add	bl,al
	add	bl,ah
	loop	romsum1
	mov	ax,bx
	pop	ds
	pop	si
	pop	bp
	ret

! unsigned ram_test(unsigned seg, unsigned off, unsigned words): the words
! at seg:off written with 55AAh and read back, then AA55h, then left 0:
! 0 if each held its pattern, else the first failing word's offset + 1.
! (Destructive: the power-on self-test's, on RAM nothing uses yet.)
_ram_test:
	push	bp
	mov	bp,sp
	push	di
	push	es
	mov	es,4[bp]
	cld
	mov	ax,#0x55AA
	call	ramt1
	jne	ramtbad
	mov	ax,#0xAA55
	call	ramt1
	jne	ramtbad
	xor	ax,ax
	mov	di,6[bp]
	mov	cx,8[bp]
	rep
	stosw
	xor	ax,ax
	jmp	ramtx
ramtbad:
	lea	ax,-1[di]		! (SCASW stepped past it: the word at DI-2, + 1)
ramtx:
	pop	es
	pop	di
	pop	bp
	ret
ramt1:					! the pattern AX written and compared: ZF clear at a mismatch
	mov	di,6[bp]
	mov	cx,8[bp]
	rep
	stosw
	mov	di,6[bp]
	mov	cx,8[bp]
	repe
	scasw
	ret

.bss
export _nmi_count
_nmi_count:	.blkw 1
export _ticks
export _irq_stray
export _servo_irqs
export _trap_last
export _trap_count
_ticks:		.blkw 2
_irq_stray:	.blkw 1
_servo_irqs:	.blkw 1
_trap_last:	.blkb 1
_trap_count:	.blkw 1
_estop_irqs:	.blkw 1
