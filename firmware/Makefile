# The main board's EPROM image, built with Debian's bcc / as86 / ld86.
#
#   make -C firmware            # images/main.rom, images/main.map.json, images/main.elf (gdb's symbols)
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
LD86    := ld86 -0 -i -d -M
LIBC    := /usr/lib/bcc/libc.a

C_MODS   := main editor intercom intercom_names intercom_gen exec runcom mcom10 mcom20 mcom20_store mcom20_boot mcom30_home mcom30_plan mcom30_move mcom30_teach mcom30_jog mcom30_pendant mlib conio servo
ASM_MODS := crt0 io serial mlibmath
# crt0 must come first: its `entry _start` roots the link.
OBJS := $(ASM_MODS:%=$(BUILD)/%.o) $(C_MODS:%=$(BUILD)/%.o) $(BUILD)/mlibtab.o

all: images/main.rom images/main.elf images/servo.rom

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

$(BUILD)/main.bin $(BUILD)/main.ldmap: $(OBJS)
	$(LD86) -o $(BUILD)/main.bin $(OBJS) $(LIBC) > $(BUILD)/main.ldmap

images/main.rom: $(BUILD)/main.bin $(BUILD)/main.ldmap $(TOP)/tools/mkrom.py
	mkdir -p images
	cd $(TOP) && $(PY) -m scara86.tools.mkrom firmware/$(BUILD)/main.bin firmware/$(BUILD)/main.ldmap firmware/images/main.rom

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

.PHONY: all clean
