"""--trace, --trace-filter and `scara86 trace`, as a firmware engineer uses them."""
import json

import pytest

from tests.tools.test_cli import HOMING_S, homing, scara86
from scara86.tools.trace import FilterError, TraceFilter


@pytest.fixture(scope="module")
def homing_trace(tmp_path_factory):
    """The first seconds of boot and ZERO-RETURN (HOMING_S), every record."""
    return homing(tmp_path_factory.mktemp("trace"), "--trace", "t.jsonl")


def test_the_trace_is_json_lines_in_time_order(homing_trace):
    recs = [json.loads(line) for line in homing_trace.read_text().splitlines()]
    assert len(recs) > 50_000
    assert [r["t_ns"] for r in recs] == sorted(r["t_ns"] for r in recs)
    io = next(r for r in recs if r["kind"] == "io")
    assert set(io) == {"t_ns", "cpu", "cycle", "pc", "kind", "space", "addr", "value", "width", "dir", "dev", "reg"}
    ret = next(r for r in recs if r["kind"] == "ret")
    assert ret["start_ns"] < ret["t_ns"]


def test_summary_counts_per_register_and_interrupt(homing_trace):
    r = scara86("trace", str(homing_trace), "--summary")
    assert r.returncode == 0, r.stderr
    out = r.stdout
    for what in ("8251A console / transmit data", "8251A console / receive data", "8259A pic / OCW2",
                 "doorbell / ring", "servo I/O J2 / DAC high", "dual-port RAM / DP_RHEAD", "8155 / timer low",
                 "RST7.5", "IRQ3"):
        assert what in out, what
    line = next(x for x in out.splitlines() if "i8086  IRQ0" in x and " eoi " in x)
    count, first, last = line.split()[-3:]
    assert int(count) >= 90 * HOMING_S and float(first) < float(last) <= HOMING_S   # (a tick each 10 ms from reset)


def test_filters_on_the_command_line_and_at_record_time(homing_trace, tmp_path):
    r = scara86("trace", str(homing_trace), "dev=console", "dir=w")
    lines = r.stdout.splitlines()
    assert r.returncode == 0 and lines and all("8251A console" in x and " w " in x for x in lines)
    banner = "".join(chr(int(x.split("-> ")[1][:2], 16)) for x in lines if "transmit data" in x)
    assert "SCARA86 robot controller" in banner
    # The same filter at record time: only those records are written.
    script = tmp_path / "hello.txt"
    script.write_text("HELLO\n")
    t = tmp_path / "f.jsonl"
    r = scara86("boot", "--script", str(script), "--nvram", "none", "--json", "--trace", str(t),
                "--trace-filter", "kind=ack,eoi", "--trace-filter", "cpu=8086")
    assert r.returncode == 0, r.stderr
    recs = [json.loads(x) for x in t.read_text().splitlines()]
    assert recs and {r["kind"] for r in recs} == {"ack", "eoi"} and {r["cpu"] for r in recs} == {"i8086"}
    r = scara86("trace", str(homing_trace), "addr=0xC0-0xC0")
    assert r.returncode == 0 and r.stdout.count("doorbell / ring") == len(r.stdout.splitlines()) >= 1


def test_filter_syntax_and_what_it_taps():
    f = TraceFilter(["cpu=8085 kind=mem", "dev=DAC"])
    assert f({"cpu": "i8085", "kind": "mem", "dev": "servo I/O J1", "reg": "DAC high"})
    assert not f({"cpu": "i8085", "kind": "mem", "dev": "servo I/O J1", "reg": "switches"})
    assert f.needs == {"mmio", "dpram85"}
    assert TraceFilter(["line=IRQ0"]).needs == {"irq", "ack", "eoi", "ret"}
    assert TraceFilter(["addr=80h-85h"]).needs == {"io", "dpram86", "mmio", "dpram85"}
    for bad, says in (("cpu=z80", "unknown CPU 'z80'"), ("kind=dma", "unknown kind 'dma'"), ("colour=red",
                                                                                             "unknown field"),
                      ("addr=zz", "'zz' is not a number"), ("addr=9-1", "runs backwards"), ("dev",
                                                                                            "expected FIELD=VALUE")):
        with pytest.raises(FilterError, match=says):
            TraceFilter([bad])


def test_bad_input_is_answered_with_what_and_where(tmp_path, homing_trace):
    r = scara86("boot", "--script", "/dev/null", "--nvram", "none", "--trace", str(tmp_path / "x.jsonl"),
                "--trace-filter", "cpu=6502")
    assert r.returncode == 2 and "unknown CPU '6502'" in r.stderr
    r = scara86("boot", "--script", "/dev/null", "--nvram", "none", "--trace-filter", "cpu=8086")
    assert r.returncode == 2 and "--trace-filter needs --trace" in r.stderr
    r = scara86("boot", "--script", "/dev/null", "--nvram", "none", "--trace", str(tmp_path / "no" / "x.jsonl"))
    assert r.returncode == 2 and "cannot write" in r.stderr
    broken = tmp_path / "broken.jsonl"
    broken.write_text(homing_trace.read_text().split("\n", 3)[0] + "\n{\"t_ns\": 5}\n")
    r = scara86("trace", str(broken))
    assert r.returncode == 2 and "broken.jsonl:2: not a trace record" in r.stderr
    r = scara86("trace", str(tmp_path / "none.jsonl"))
    assert r.returncode == 2 and "cannot read" in r.stderr


def test_a_compressed_trace_holds_the_same_records_and_reads_back(homing_trace, tmp_path):
    import gzip
    gz = homing(tmp_path, "--trace", "t.jsonl.gz")
    assert gz.read_bytes()[:2] == b"\x1f\x8b"
    assert gzip.decompress(gz.read_bytes()) == homing_trace.read_bytes()
    assert gz.stat().st_size * 5 < homing_trace.stat().st_size
    plain, packed = scara86("trace", str(homing_trace), "--summary"), scara86("trace", str(gz), "--summary")
    assert packed.returncode == 0 and packed.stdout == plain.stdout
    # cut short (a run killed before it closed the file): the records before, then one line that says so
    cut = tmp_path / "cut.jsonl.gz"
    cut.write_bytes(gz.read_bytes()[: gz.stat().st_size // 2])
    r = scara86("trace", str(cut))
    assert r.returncode == 2 and "ends short" in r.stderr and "Traceback" not in r.stderr
    assert r.stdout.count("\n") > 1000
