# The main board's EPROM image, built with Debian's bcc / as86 / ld86.
#
#   make -C firmware            # images/main.rom (both banks, 128 KB), images/main.map.json,
#                               # images/main.elf (gdb's symbols); prints each bank's free bytes
#
# Sources keep the paper's module names (Table 1): main.c is MAIN.
# board.h / board.inc are generated from emulator/board.py, the one
# description of ports and memory.  The images are committed; the tests
# rebuild them and compare byte for byte.

PY      ?= python3
TOP     := $(abspath ..)
BUILD   := build
BCC     := bcc -0 -ansi
AS86    := as86 -0
LIBC    := /usr/lib/bcc/libc.a

C_MODS   := main editor intercom intercom_names intercom_gen exec runcom mcom10 mcom20 mcom20_store mcom20_boot mcom30_home mcom30_plan mcom30_move mcom30_teach mcom30_jog mcom30_pendant mcom30_state mlib conio servo diag diag_test
ASM_MODS := crt0 io ioport serial mlibmath
# The modules linked into bank 2 (D000:0000, the board's revision B): MCOM-30
# whole, the arm's motion, teach, jog and pendant.  Everything else is bank 1,
# crt0 first after the gates (tools/banks.py): its `entry _start` roots the link.
BANK2_MODS := mcom30_home mcom30_plan mcom30_move mcom30_teach mcom30_jog mcom30_pendant diag_test
# ... and the leaf routines MCOM-30 calls thousands of times a second (the
# ports, the dual-port RAM, MLIB-C's fixed-point multiply), linked into both
# banks: a near call each side instead of a gate (no data shared: checked).
BOTH_MODS := ioport mlibmath
OBJS := $(ASM_MODS:%=$(BUILD)/%.o) $(C_MODS:%=$(BUILD)/%.o) $(BUILD)/mlibtab.o
BANK2_OBJS := $(BANK2_MODS:%=$(BUILD)/%.o)
BOTH_OBJS := $(BOTH_MODS:%=$(BUILD)/%.o)
comma := ,
empty :=
space := $(empty) $(empty)

all: images/main.rom images/main.elf images/servo.rom sizes

# Each bank's bytes used and free, on every build (tools/mkrom.py).
sizes: images/main.rom
	@cd $(TOP) && $(PY) -m scara86.tools.mkrom --sizes firmware/images/main.map.json

# (sim/params.py only: the build reads the arm's numbers as data, never MuJoCo.)
$(BUILD)/board.h $(BUILD)/board.inc $(BUILD)/servo.inc $(BUILD)/arm.h $(BUILD)/arm.inc $(BUILD)/commands.h: $(TOP)/emulator/board.py $(TOP)/tools/genheader.py $(TOP)/sim/params.py main/tokens.h
	mkdir -p $(BUILD)
	cd $(TOP) && $(PY) -m scara86.tools.genheader firmware/$(BUILD)

# MLIB-C's tables, generated (tools/gentables.py).
$(BUILD)/mlibtab.c: $(TOP)/tools/gentables.py
	mkdir -p $(BUILD)
	cd $(TOP) && $(PY) -m scara86.tools.gentables firmware/$(BUILD)

$(BUILD)/mlibtab.o: $(BUILD)/mlibtab.c
	$(BCC) -c $< -o $@

$(BUILD)/%.o: main/%.c main/*.h $(BUILD)/board.h $(BUILD)/arm.h $(BUILD)/commands.h
	$(BCC) -I$(BUILD) -Imain -c $< -o $@

# as86 resolves `include board.inc` from the current directory, and
# refuses long path names: it runs inside build/ with relative ones.
$(BUILD)/%.o: main/%.s $(BUILD)/board.inc
	cd $(BUILD) && $(AS86) -o $*.o ../$<

# Which module goes where, kept so that a change of the lists links again.
$(BUILD)/banks.mods: FORCE
	@mkdir -p $(BUILD)
	@echo '$(BANK2_MODS) | $(BOTH_MODS)' | cmp -s - $@ || echo '$(BANK2_MODS) | $(BOTH_MODS)' > $@

# Two links, one a bank, and the gates between them (tools/banks.py).
$(BUILD)/bank1.bin $(BUILD)/bank2.bin $(BUILD)/gates.json: $(OBJS) $(BUILD)/banks.mods $(TOP)/tools/banks.py
	cd $(TOP) && $(PY) -m scara86.tools.banks firmware/$(BUILD) --bank2 "$(subst $(space),$(comma),$(BANK2_OBJS:%=firmware/%))" \
		--both "$(subst $(space),$(comma),$(BOTH_OBJS:%=firmware/%))" $(OBJS:%=firmware/%) $(LIBC)

images/main.rom: $(BUILD)/bank1.bin $(BUILD)/bank2.bin $(BUILD)/gates.json $(TOP)/tools/mkrom.py
	mkdir -p images
	cd $(TOP) && $(PY) -m scara86.tools.mkrom firmware/$(BUILD) firmware/images/main.rom

# GDB's symbol file: the image, its map's symbols and bcc's frames (tools/elfsyms.py).
images/main.elf: images/main.rom $(TOP)/tools/elfsyms.py
	cd $(TOP) && $(PY) -m scara86.tools.elfsyms --rom firmware/images/main.rom -o firmware/images/main.elf

# The servo board's 8 KB EPROM, by the project's own 8085 assembler.
SERVO_SRCS := $(wildcard servo/*.asm)
images/servo.rom: $(SERVO_SRCS) $(BUILD)/servo.inc $(wildcard $(TOP)/tools/asm85*.py)
	mkdir -p images
	cd $(TOP) && $(PY) -m scara86.tools.asm85 firmware/servo/servo.asm -I firmware/$(BUILD) \
		-o firmware/images/servo.rom --size 0x2000 --fill 0xFF --checksum \
		--lst firmware/$(BUILD)/servo.lst --map firmware/images/servo.map.json

clean:
	rm -rf $(BUILD)

.PHONY: all clean sizes FORCE
FORCE:
