"""--video / --frames: the arm on film, without changing the run."""
import json

import imageio.v2 as imageio
from PIL import Image

from scara86.emulator.clock import MASTER_HZ
from scara86.emulator.console import ConsoleSession
from tests.emulator.test_probe import machine
from tests.tools.test_cli import scara86

SCRIPT = ["EDIT W", "DELAY 150", "E", "RUN W"]


def test_a_filmed_run_is_the_same_run_and_the_film_has_every_frame(tmp_path):
    script = tmp_path / "s.txt"
    script.write_text("\n".join(SCRIPT + ["@wait 5"]) + "\n")      # (the run lasts its 3 s)
    video, frames = tmp_path / "w.mp4", tmp_path / "frames"
    common = ("boot", "--script", str(script), "--nvram", "none", "--seconds", "3", "--json")
    plain = scara86(*common)
    filmed = scara86(*common, "--video", str(video), "--frames", str(frames))
    a, b = json.loads(plain.stdout), json.loads(filmed.stdout)
    for key in ("console", "cycles", "busy_cycles", "instructions", "robot"):
        assert a[key] == b[key], key
    n = 3 * 25 + 1                                  # frames at 0, 1/25, ... 3 s
    assert b["film"]["frames"] == n and "film:" in filmed.stderr
    pngs = sorted(frames.glob("frame*.png"))
    assert len(pngs) == n and Image.open(pngs[-1]).size == (640, 480)
    reader = imageio.get_reader(str(video))
    assert reader.count_frames() == n
    first = reader.get_data(0)
    assert first.shape == (480, 640, 3) and first.std() > 10      # a picture, not a blank


def test_the_overlay_names_the_program_line_running():
    from scara86.tools.film import Film
    m = machine()
    s = ConsoleSession(m)
    s.run_script(SCRIPT[:3], 20 * MASTER_HZ)
    film = Film(m, waiting=s.waiting_for_input)
    try:
        assert film.program_line() == "at the prompt"
        s.type(b"RUN W\r")
        m.run(m.clock.now + MASTER_HZ // 2)
        lines = film.overlay()
        assert lines[2] == "RUN W line 1: DELAY 150"
        assert lines[0].startswith(f"t = {m.clock.now / MASTER_HZ:7.2f} s") and "gripper open" in lines[0]
        film.frame()
        assert film.count == 1
    finally:
        film.close()


def test_view_without_a_display_says_so_and_what_to_use_instead():
    import os
    import subprocess
    import sys
    from tests.conftest import ROOT
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    r = subprocess.run([sys.executable, "-m", "scara86.tools.cli", "boot", "--nvram", "none", "--view", "--seconds",
                        "1"],
                       cwd=ROOT, capture_output=True, text=True, input="", env=env)
    assert r.returncode == 2 and "--view needs a display" in r.stderr and "--video" in r.stderr
