"""The arm on film: MuJoCo's scene rendered offscreen as the run goes.

`--video FILE.mp4` (encoded by imageio's ffmpeg, which ships its own
encoder) and `--frames DIR` (one PNG per frame) on `scara86 boot` and
`scara86 demo`.  A frame is taken at the first quantum boundary at or after
each 1/FPS emulated second, so the film's clock is the controller's, not
the host's.  Each frame carries an overlay: emulated time, the program line
the 8086 is running (the EXEC's current record, found in the CMOS store
through the symbol map), the four joints and the gripper.

Rendering only reads MuJoCo's state (mjv_updateScene copies it into the
scene): a run with a film is the same run, cycle for cycle, as one without
(tests/tools/test_film.py).  Offscreen GL: EGL, else OSMesa (MUJOCO_GL is
set before MuJoCo is first imported, `prepare_gl`).
"""
from __future__ import annotations

import math
import os

from scara86.emulator.clock import MASTER_HZ

FPS = 25
SIZE = (640, 480)
# A three-quarter view of the base, the pallet and the feeder (a free
# camera: the model itself is left as it is).
LOOKAT = (0.40, 0.0, 0.25)
DISTANCE, AZIMUTH, ELEVATION = 1.8, 135.0, -30.0


class FilmError(ValueError):
    pass


def prepare_gl() -> None:
    """Choose an offscreen GL before MuJoCo is imported: EGL where the host
    has it, else OSMesa (software)."""
    if "MUJOCO_GL" in os.environ:
        return
    import ctypes.util
    os.environ["MUJOCO_GL"] = "egl" if ctypes.util.find_library("EGL") else "osmesa"


class Film:
    def __init__(self, machine, video: str | None = None, frames: str | None = None,
                 fps: int = FPS, size=SIZE, waiting=None):
        """`waiting()`: true while the console waits at a prompt (no program
        line is then shown)."""
        if machine.bridge is None:
            raise FilmError("--video / --frames need the arm (leave out --no-arm and --servo-rom none)")
        import mujoco
        self.machine = machine
        self.arm = machine.bridge.arm
        self.fps = fps
        self.period = MASTER_HZ // fps
        self.render_s = 0.0            # wall time spent rendering and encoding
        self.next = machine.clock.now
        self.count = 0
        self.frames_dir = frames
        w, h = size
        try:
            self.renderer = mujoco.Renderer(self.arm.model, h, w)
        except Exception as e:                       # (no GL at all on this host)
            raise FilmError(f"cannot render offscreen ({os.environ.get('MUJOCO_GL')}): {e}") from None
        self.camera = mujoco.MjvCamera()
        self.camera.lookat[:] = LOOKAT
        self.camera.distance, self.camera.azimuth, self.camera.elevation = DISTANCE, AZIMUTH, ELEVATION
        self.writer = None
        try:
            if frames:
                os.makedirs(frames, exist_ok=True)
            if video:
                import imageio.v2 as imageio
                self.writer = imageio.get_writer(video, fps=fps, codec="libx264", quality=7,
                                                 macro_block_size=16, ffmpeg_log_level="error")
        except OSError as e:
            raise FilmError(f"cannot write {getattr(e, 'filename', None) or video or frames}: {e.strerror}") from None
        from PIL import ImageFont
        self.font = ImageFont.load_default(size=15)
        self._syms = machine.main.symbols
        self.waiting = waiting

    def check(self) -> None:
        """Between two quanta: the frames due by now."""
        while self.machine.clock.now >= self.next:
            self.frame()
            self.next += self.period

    def frame(self) -> None:
        import time
        t0 = time.perf_counter()
        self._frame()
        self.render_s += time.perf_counter() - t0

    def _frame(self) -> None:
        import numpy as np
        from PIL import Image, ImageDraw
        self.renderer.update_scene(self.arm.data, camera=self.camera)
        img = Image.fromarray(self.renderer.render())
        draw = ImageDraw.Draw(img)
        lines = self.overlay()
        pad, step = 6, 18
        top = img.height - pad * 2 - step * len(lines)          # (a band along the bottom: the arm stays in view)
        draw.rectangle((0, top, img.width, img.height), fill=(0, 0, 0))
        for k, text in enumerate(lines):
            draw.text((pad, top + pad + step * k), text, fill=(255, 255, 255), font=self.font)
        if self.writer is not None:
            self.writer.append_data(np.asarray(img))
        if self.frames_dir:
            img.save(os.path.join(self.frames_dir, f"frame{self.count:05d}.png"))
        self.count += 1

    def overlay(self) -> list:
        m = self.machine
        q = self.arm.q()
        joints = (f"J1 {math.degrees(q[0]):+7.2f} deg   J2 {math.degrees(q[1]):+7.2f} deg   "
                  f"Z {1000 * q[2]:6.1f} mm   R {math.degrees(q[3]):+7.2f} deg")
        grip = "closed" if self.arm.gripper_closed else "open"
        return [f"t = {m.clock.now / MASTER_HZ:7.2f} s (emulated)    gripper {grip}", joints, self.program_line()]

    def program_line(self) -> str:
        """The line the EXEC is running: its program, number and source."""
        from scara86.tools import icode
        board = self.machine.main
        if "_exec_rec" not in self._syms or "_store" not in self._syms:
            return ""
        if self.waiting is not None and self.waiting():
            return "at the prompt"
        rec = int.from_bytes(board.read_symbol("_exec_rec", 2), "little")
        ptr = int.from_bytes(board.read_symbol("_store", 2), "little")
        found = icode.line_at(icode.store_bytes(board), rec - ptr) if rec else None
        return "program: (none running)" if found is None else "RUN {} line {}: {}".format(*found)

    def close(self) -> None:
        if self.writer is not None:
            self.writer.close()
            self.writer = None
        self.renderer.close()


class View:
    """--view: MuJoCo's interactive viewer beside the console, showing the
    arm as the run goes (read only: it syncs from the run's MjData between
    quanta, at most 30 times a second of wall time).  Needs a display."""

    def __init__(self, machine):
        import time
        if machine.bridge is None:
            raise FilmError("--view needs the arm (leave out --no-arm and --servo-rom none)")
        if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
            raise FilmError("--view needs a display (no DISPLAY or WAYLAND_DISPLAY here); "
                            "--video FILE.mp4 films the arm offscreen")
        import mujoco.viewer
        self.arm = machine.bridge.arm
        self.handle = mujoco.viewer.launch_passive(self.arm.model, self.arm.data,
                                                   show_left_ui=False, show_right_ui=False)
        self._clock = time.perf_counter
        self._last = 0.0

    def check(self) -> None:
        now = self._clock()
        if now - self._last >= 1 / 30 and self.handle.is_running():
            self._last = now
            self.handle.sync()

    def close(self) -> None:
        self.handle.close()
