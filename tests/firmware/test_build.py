"""The committed EPROM image is what the sources build, byte for byte."""
import json
import shutil
import subprocess
import sys

from tests.conftest import MAIN_ROM, ROOT


def test_rebuild_is_byte_identical(tmp_path):
    for tool in ("bcc", "as86", "ld86"):
        assert shutil.which(tool), f"{tool} is missing: `make test` installs Debian's bcc and bin86"
    fw = tmp_path / "firmware"
    shutil.copytree(ROOT / "firmware", fw, ignore=shutil.ignore_patterns("build", "images"))
    (fw / "images").mkdir()
    # The firmware Makefile runs the generators from the project's top.
    top = tmp_path
    for d in ("emulator", "tools", "sim"):
        shutil.copytree(ROOT / d, top / d, ignore=shutil.ignore_patterns("__pycache__"))
    r = subprocess.run(["make", "-C", str(fw), f"PY={sys.executable}"], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
    for image in ("main.rom", "servo.rom"):
        committed = MAIN_ROM.with_name(image)
        assert (fw / "images" / image).read_bytes() == committed.read_bytes(), image
        built_map = json.loads((fw / "images" / image).with_suffix(".map.json").read_text())
        assert built_map == json.loads(committed.with_suffix(".map.json").read_text()), image
    assert (fw / "images" / "main.elf").read_bytes() == MAIN_ROM.with_suffix(".elf").read_bytes(), "main.elf"


def test_servo_image_is_sealed_and_starts_at_reset():
    from scara86.emulator.romimage import load_servo
    img = load_servo(str(MAIN_ROM.with_name("servo.rom")))
    assert len(img) == 0x2000 and sum(img) % 256 == 0
    assert img[0] == 0xC3                     # JMP START at the 8085's reset address
    syms = json.loads(MAIN_ROM.with_name("servo.map.json").read_text())["symbols"]
    assert {"START", "TICK", "BELL", "ESTOP"} <= set(syms)


def test_symbol_map_names_the_console_driver_and_entry():
    doc = json.loads(MAIN_ROM.with_suffix(".map.json").read_text())
    syms = doc["symbols"]
    assert syms["_start"]["section"] == "text" and syms["_start"]["addr"].startswith("F000:")
    for name in ("_con_wait", "_con_head", "_con_tail", "_ticks"):
        assert syms[name]["addr"].startswith("0800:") and syms[name]["size"] > 0
    assert syms["_con_rxbuf"]["size"] == 64
    # INTER-COM's code generators keep the paper's names (Table 2).
    for gen in ("_inter_line", "_inter_commit", "_editor", "_store", "_edit_buf"):
        assert gen in syms
    from scara86.tools.icode import tokens
    table, _ = tokens()
    for cmd in table.values():
        assert "_" + cmd.generator in syms, cmd.generator


def test_every_function_has_a_checked_prototype(tmp_path):
    """bcc (with -ansi, through unproto) checks no prototypes, so the host's
    C compiler does: every global function of the firmware is declared in
    its module's header before use and defined to match it."""
    assert shutil.which("gcc"), "gcc is missing: `make test` installs it"
    fw = ROOT / "firmware"
    gen = subprocess.run([sys.executable, "-m", "scara86.tools.genheader", str(tmp_path)], capture_output=True,
                         text=True, cwd=ROOT)
    assert gen.returncode == 0, gen.stderr
    sources = sorted((fw / "main").glob("*.c"))
    assert len(sources) >= 14
    for src in sources:
        r = subprocess.run(["gcc", "-fsyntax-only", "-std=gnu89", "-Werror", "-Wmissing-prototypes",
                            "-Wimplicit-function-declaration", "-Wreturn-type", f"-I{tmp_path}", f"-I{fw / 'main'}",
                            str(src)], capture_output=True, text=True)
        assert r.returncode == 0, f"{src.name}:\n{r.stderr}"


def test_the_firmware_files_are_small_and_keep_the_papers_module_names():
    main = ROOT / "firmware" / "main"
    sizes = {p.name: len(p.read_text().splitlines()) for p in list(main.glob("*.c")) + list(main.glob("*.s"))
             + list((ROOT / "firmware" / "servo").glob("*.asm"))}
    big = {n: k for n, k in sizes.items() if k >= 450}
    assert not big, big
    for module in ("main", "editor", "intercom", "exec", "runcom", "mcom10", "mcom20", "mcom30", "mlib"):
        assert any(n.startswith(module) for n in sizes), module       # the paper's name stays visible
        assert (main / f"{module}.h").exists(), f"{module}: no header of its own"
