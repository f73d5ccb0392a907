! crt0.s -- reset entry of the main board's EPROM (8086, as86 syntax).
!
! The reset vector at FFFF:0000 (written by tools/mkrom.py) jumps here with
! interrupts off and every segment but CS zero.  We set up the C world of
! bcc's small model -- DS = SS = ES = DATA_SEG, data copied from the EPROM,
! bss cleared, a stack at the top of RAM -- fill the interrupt vector table,
! and call main().  The linker (ld86 -i -d) places the initialised data
! after the code, __segoff paragraphs from the start of the image.

include board.inc

.text
entry _start
export _start
.globl _main
.globl __edata
.globl __end
.globl __segoff
.globl _int_tick
.globl _int_console
.globl _int_pendant
.globl _int_irq_other
.globl _int_servo
.globl _int_estop
.globl _int_ignore
.globl _trap_divide
.globl _trap_step
.globl _trap_nmi
.globl _trap_break
.globl _trap_overflow

_start:
	cli
	cld
	mov	ax,#DATA_SEG
	mov	ss,ax
	mov	sp,#STACK_TOP
	mov	es,ax
! copy the initialised data from CS:__segoff*16 to DATA_SEG:0
	mov	ax,cs
	mov	ds,ax
	mov	si,#__segoff
	mov	cl,#4
	shl	si,cl
	xor	di,di
	mov	cx,#__edata
	rep
	movsb
! clear bss
	mov	ax,es
	mov	ds,ax
	mov	di,#__edata
	mov	cx,#__end
	sub	cx,di
	xor	al,al
	rep
	stosb
! bank 2 (D000, the board's revision B): its initialised data and its bss
! by its header (tools/banks.py, tools/mkrom.py): "B2", ROM offset, data
! segment offset and length of the data, offset and length of the bss.
! Without its header (the socket empty: FFh) the firmware cannot run.
	mov	ax,#ROM2_SEG
	mov	ds,ax
	cmp	word ptr [0],#$3242
	je	bank2
	br	_no_bank2
bank2:
	mov	si,[2]
	mov	di,[4]
	mov	cx,[6]
	rep
	movsb
	mov	di,[8]
	mov	cx,[10]
	xor	al,al
	rep
	stosb
	mov	ax,es
	mov	ds,ax
! the interrupt vector table: everything to int_ignore first ...
	xor	ax,ax
	mov	es,ax
	xor	di,di
	mov	cx,#256
fill:
	mov	ax,#_int_ignore
	stosw
	mov	ax,cs
	stosw
	loop	fill
! ... then the 8086's own traps (vectors 0-4) ...
	mov	di,#0
	mov	ax,#_trap_divide
	call	setvec
	mov	ax,#_trap_step
	call	setvec
	mov	ax,#_trap_nmi
	call	setvec
	mov	ax,#_trap_break
	call	setvec
	mov	ax,#_trap_overflow
	call	setvec
! ... then the 8259A's eight inputs at PIC_VECTOR_BASE: each to
! int_irq_other (it sends the EOI), and the lines of board.MAIN_IRQS that
! the firmware serves to their handlers, by their generated vector offsets
! (board.inc: VEC_<name>).
	mov	di,#PIC_VECTOR_BASE*4
	mov	bx,#8
irqs:
	mov	ax,#_int_irq_other
	call	setvec
	dec	bx
	jnz	irqs
	mov	di,#VEC_TICK
	mov	ax,#_int_tick
	call	setvec
	mov	di,#VEC_CONSOLE
	mov	ax,#_int_console
	call	setvec
	mov	di,#VEC_PENDANT
	mov	ax,#_int_pendant
	call	setvec
	mov	di,#VEC_SERVO
	mov	ax,#_int_servo
	call	setvec
	mov	di,#VEC_ESTOP
	mov	ax,#_int_estop
	call	setvec
	mov	ax,#DATA_SEG
	mov	es,ax
	call	_main
dead:
	cli
	hlt
	jmp	dead

! Bank 2's EPROM holds no firmware: stopped here (the host's loader says
! so before it comes to this: tools/session.py).
export _no_bank2
_no_bank2:
	cli
	hlt
	br	_no_bank2

! Where a host tool's call into the firmware returns (tools/fwcall.py):
! HLT, and HLT again after any interrupt.
export _fw_return
_fw_return:
	hlt
	jmp	_fw_return

! ES:DI -> vector; AX = handler offset in this code segment.
setvec:
	stosw
	mov	ax,cs
	stosw
	ret
