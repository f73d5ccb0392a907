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


def test_servo_image_is_sealed_and_starts_at_reset():
    from emulator.romimage import load_servo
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
    from tools.icode import tokens
    table, _ = tokens()
    for cmd in table.values():
        assert "_" + cmd.generator in syms, cmd.generator
