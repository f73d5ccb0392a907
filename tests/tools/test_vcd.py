"""--vcd: the waveforms parsed back, checked against the board's timing."""
import bisect

import pytest

from scara86.emulator import board as B
from tests.tools.test_cli import homing
from scara86.tools.vcd import read_vcd

TICK_NS = 2_000_000                      # 6144 T-states of 3.072 MHz
T_NS = 1e9 / B.CPU8085.hz


@pytest.fixture(scope="module")
def waves(tmp_path_factory):
    path = homing(tmp_path_factory.mktemp("vcd"), "--vcd", "w.vcd")
    assert path.read_text().startswith("$date")
    return read_vcd(str(path))


def rises(sig):
    return [t for t, v in sig if v == 1]


def spans(sig):
    """[(start, end)] of a 1-bit signal's high intervals."""
    out, start = [], None
    for t, v in sig:
        if v == 1 and start is None:
            start = t
        elif v == 0 and start is not None:
            out.append((start, t))
            start = None
    return out


def test_the_servo_tick_span_recurs_every_2_ms(waves):
    starts = rises(waves["servo.tick_handler"])
    assert len(starts) >= 700
    gaps = [b - a for a, b in zip(starts, starts[1:])]
    # Each start follows its timer edge by the 12-T-state restart plus what is
    # left of the instruction the 8085 was in (at most 18 T-states).
    assert all(abs(g - TICK_NS) <= 18 * T_NS for g in gaps), (min(gaps), max(gaps))
    assert sum(gaps) / len(gaps) == pytest.approx(TICK_NS, abs=20)
    edges = rises(waves["servo.RST7_5"])
    assert all(abs(b - a - TICK_NS) <= 1 for a, b in zip(edges, edges[1:]))     # the 8155: exact (ns rounded)


def test_the_8086_tick_every_10_ms(waves):
    edges = rises(waves["main.IRQ0"])
    assert len(edges) >= 140
    assert all(abs(b - a - 10_000_000) <= 1 for a, b in zip(edges, edges[1:]))
    for start, end in spans(waves["main.tick_handler"]):
        k = bisect.bisect_right(edges, start) - 1
        # (within 2 ms: its monitors' part runs with interrupts on, so a
        # console character or the servo board's IRQ3 may come in the middle)
        assert 0 <= start - edges[k] < 1_000_000 and end - start < 2_000_000


def test_dac_values_change_inside_the_servo_tick_spans_only(waves):
    ticks = spans(waves["servo.tick_handler"])
    starts = [a for a, _ in ticks]
    changed = 0
    for axis in B.AXIS_NAMES:
        for t, v in waves[f"servo.{axis}.dac"][1:]:
            k = bisect.bisect_right(starts, t) - 1
            assert k >= 0 and ticks[k][0] <= t <= ticks[k][1], (axis, t)
            changed += 1
    assert changed > 100                  # homing moves the axes: real changes, not just 0 V


def test_positions_setpoints_serial_bytes_and_brake(waves):
    moved = [a for a in B.AXIS_NAMES if len({v for _, v in waves[f"servo.{a}.position"]}) > 5]
    assert moved and all(len(waves[f"servo.{a}.setpoint"]) > 5 for a in moved)
    tx = [v for _, v in waves["console.tx"] if v != "z"]
    assert "SCARA86 robot controller" in "".join(map(chr, tx))
    rx = [v for _, v in waves["console.rx"] if v != "z"]
    assert bytes(rx) == b"ZERO-RETURN\r"
    assert waves["servo.brake"][-1][1] in (0, 1) and waves["main.IRQ3"] and waves["servo.RST6_5"]


def test_a_resumed_run_draws_from_where_the_machine_stands(tmp_path):
    """A state saved mid-homing without instruments, loaded with --vcd (the
    probe's hooks in place): the waveforms start at the state's time with
    the axes' values there, and from then on are the uninterrupted run's."""
    from tests.tools.test_cli import scara86
    script = tmp_path / "s.txt"
    script.write_text("ZERO-RETURN\n")
    state, resumed, whole = tmp_path / "a.state", tmp_path / "r.vcd", tmp_path / "w.vcd"
    r = scara86("boot", "--nvram", "none", "--script", str(script), "--save-state", str(state), "--at", "1.8",
                "--seconds", "1.85")
    assert state.exists(), r.stderr
    r = scara86("boot", "--nvram", "none", "--load-state", str(state), "--seconds", "3.8", "--vcd", str(resumed))
    assert "no part of a machine's state" not in r.stderr and resumed.exists(), r.stderr
    scara86("boot", "--nvram", "none", "--script", str(script), "--seconds", "3.8", "--vcd", str(whole))
    a, b = read_vcd(str(resumed)), read_vcd(str(whole))
    moving = [k for k in a if k.endswith(".position") and a[k][0][1] != 0]
    assert moving, {k: a[k][:1] for k in a if k.endswith(".position")}       # (not power-on's zeros)
    assert all(sig[0][0] == 1_800_000_000 for sig in a.values())
    for name in moving + ["servo.tick_handler", "main.tick_handler", "servo.J1.dac"]:
        later = [(t, v) for t, v in b[name] if t > 1_810_000_000]
        assert [(t, v) for t, v in a[name] if t > 1_810_000_000] == later, name
        assert len(later) > 50, name
