# scara86 -- the two commands of the README, and what they need.
#
#   make demo    boot the controller and run the demonstration
#   make test    the whole test suite (installs what it needs first), after
#                make lint: ruff, and the layers' contracts (pyproject.toml)
#   make sweep   the CMOS store's power-cut test at every write (long)
#   make fuzz    the console fuzzed with 10,000 lines (long)
#
# Set-up is part of both: a virtual environment with the Python packages,
# and for the tests (which rebuild the firmware) Debian's bcc and bin86.

PYTHON ?= python3
TEST_WORKERS ?= 2
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

.PHONY: demo test lint sweep fuzz firmware toolchain bench clean

$(STAMP): pyproject.toml constraints.txt
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -c constraints.txt -e '.[test]'
	touch $@

toolchain:
	@if ! command -v bcc >/dev/null || ! command -v as86 >/dev/null || ! command -v ld86 >/dev/null; then \
		echo "installing Debian's bcc and bin86"; \
		SUDO=$$( [ "$$(id -u)" = 0 ] || echo sudo ); \
		$$SUDO apt-get update -qq && $$SUDO apt-get install -y -qq bcc bin86; \
	fi
	@if ! command -v gdb >/dev/null && ! command -v gdb-multiarch >/dev/null; then \
		echo "installing gdb (the --gdb stub is tested against it)"; \
		SUDO=$$( [ "$$(id -u)" = 0 ] || echo sudo ); \
		$$SUDO apt-get update -qq && $$SUDO apt-get install -y -qq gdb; \
	fi
	@if ! command -v gcc >/dev/null; then \
		echo "installing gcc (the firmware's prototypes are checked with it)"; \
		SUDO=$$( [ "$$(id -u)" = 0 ] || echo sudo ); \
		$$SUDO apt-get update -qq && $$SUDO apt-get install -y -qq gcc; \
	fi

# (warm: the native code compiled into the user's cache first, once a
# version, so that the demo's figures are a warm run's: emulator/jitcache.py)
demo: $(STAMP)
	$(VENV)/bin/scara86 warm
	$(VENV)/bin/scara86 demo --nvram none

firmware: $(STAMP) toolchain
	$(MAKE) -C firmware PY=$(abspath $(PY))

# two workers (pytest-xdist): the suite's runs are single-threaded
test: lint $(STAMP) toolchain
	$(VENV)/bin/scara86 warm
	$(PY) -m pytest -q -n $(TEST_WORKERS)

# pyflakes and pycodestyle over the tree; the import graph against the
# layers (docs/architecture.md)
lint: $(STAMP)
	$(VENV)/bin/ruff check --quiet .
	$(PY) dev/check_layers.py

# The power-cut sweep at every write into the CMOS store (tests/firmware/
# test_store_power.py), and every byte of a populated store corrupted two
# ways (tests/firmware/test_store_bytes.py); make test takes a sample of
# each.  About 40 minutes.
sweep: $(STAMP) toolchain
	SCARA86_FULL_SWEEP=1 $(PY) -m pytest -q -s tests/firmware/test_store_power.py -k cut_point
	SCARA86_FULL_SWEEP=1 $(PY) -m pytest -q -s tests/firmware/test_store_bytes.py

# The console fuzzed with 10,000 lines at the editor and 5,000 at the
# monitor (make test runs 600 and 300).  About ten minutes.
fuzz: $(STAMP) toolchain
	SCARA86_FUZZ_LINES=10000 $(PY) -m pytest -q -s tests/firmware/test_fuzz.py

bench: $(STAMP)
	for b in benchmarks/*.py; do $(PY) $$b || exit 1; done

clean:
	$(MAKE) -C firmware clean
	rm -rf $(VENV)
