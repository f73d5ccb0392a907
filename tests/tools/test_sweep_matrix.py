"""A sweep's matrix file: its cells, and every bad key or value refused
before anything runs, naming the file, the line and what is wrong."""
import pytest

from scara86.tools.sweep_matrix import MatrixError, load

GOOD = """\
[sweep]
seconds = 25.0
baselines = "baselines"
check = ["servo.duration.max", "main.latency.max"]

[axes]
script = { demo = "palletize.txt" }
servo_rom = { committed = "", other = "other.rom" }
gains = { default = [], soft = [[1, 20, 2, 40], [2, 8, 2, 20]], stiff = [[1, 60, 4, 90]] }

[[exclude]]
servo_rom = "other"
gains = "stiff"

[tolerance]
"servo.duration.max" = 60
"""


def write(tmp_path, text, name="m.toml"):
    (tmp_path / "other.rom").write_bytes(b"\xff" * 16)
    p = tmp_path / name
    p.write_text(text)
    return str(p)


def test_the_cells_are_the_product_less_the_excluded_named_by_their_values(tmp_path):
    m = load(write(tmp_path, GOOD))
    names = [c.name for c in m.cells]
    assert len(names) == 1 * 2 * 3 - 1 and "script=demo,servo_rom=other,gains=stiff" not in names
    assert names[0] == "script=demo,servo_rom=committed,gains=default"
    cell = next(c for c in m.cells if c.values == {"script": "demo", "servo_rom": "other", "gains": "soft"})
    assert cell.params["gains"] == [[1, 20, 2, 40], [2, 8, 2, 20]]
    assert cell.params["servo_rom"] == str(tmp_path / "other.rom")
    assert cell.params["script"].endswith("examples/palletize.txt")      # (the shipped example)
    assert m.seconds == 25.0 and m.tolerance == {"servo.duration.max": 60}
    assert m.baselines == str(tmp_path / "baselines")
    assert [c.name for c in m.only("gains=soft")] == ["script=demo,servo_rom=committed,gains=soft",
                                                       "script=demo,servo_rom=other,gains=soft"]


def test_a_list_of_cells_instead_of_the_product(tmp_path):
    text = GOOD.split("[[exclude]]")[0] + '[[cell]]\nscript = "demo"\nservo_rom = "other"\ngains = "soft"\n'
    m = load(write(tmp_path, text))
    assert [c.name for c in m.cells] == ["script=demo,servo_rom=other,gains=soft"]


@pytest.mark.parametrize("change,says,line", [
    # an unknown axis
    (("gains = {", "payload_kg = { light = 0.5 }\ngains = {"), "payload_kg: unknown axis", 9),
    # a friction factor out of range, a physics step of the wrong type
    (("gains = {", "friction = { x = 10 }\ngains = {"), "friction.x: a factor on every joint", 9),
    (("gains = {", 'physics_dt = { fine = "0.1 ms" }\ngains = {'), "physics_dt.fine: the physics step", 9),
    # a payload the arm cannot carry
    (("gains = {", "payload = { light = 0.5, huge = 50.0 }\ngains = {"), "payload.huge: a payload in kg", 9),
    # a value of the wrong type
    (("soft = [[1, 20, 2, 40], [2, 8, 2, 20]]", 'soft = "high"'), "gains.soft: a list of [axis, kp, ki, kd]", 9),
    # a gain out of its range
    (("[1, 60, 4, 90]", "[1, 60, 9, 90]"), "ki 9 is outside 0..8", 9),
    # an image that is not there
    (('other = "other.rom"', 'other = "missing.rom"'), "no such file 'missing.rom'", 8),
    # every cell excluded
    (('servo_rom = "other"\ngains = "stiff"', 'script = "demo"'), "no cell", 11),
    # a tolerance on a figure that does not exist
    (('"servo.duration.max" = 60', '"servo.durations.max" = 60'), "servo.durations.max: no such figure", 16),
    # a key [sweep] does not know
    (("seconds = 25.0", "second = 25.0"), "second: unknown key", 2),
    # a product past what a sweep takes (100 x 100 x 100 cells)
    (('script = { demo = "palletize.txt" }',
      "script = { " + ", ".join(f's{i} = "palletize.txt"' for i in range(100)) + " }\n"
      "payload = { " + ", ".join(f"p{i} = {i / 100}" for i in range(100)) + " }\n"
      "friction = { " + ", ".join(f"f{i} = {1 + i / 100}" for i in range(100)) + " }"),
     "a product of 6,000,000 cells, over the 100,000", 6),
    # not TOML at all
    (("[axes]", "[axes"), "not TOML", None),
])
def test_a_bad_matrix_is_one_line_naming_where_and_what(tmp_path, change, says, line):
    text = GOOD.replace(*change)
    assert text != GOOD
    with pytest.raises(MatrixError) as e:
        load(write(tmp_path, text))
    msg = str(e.value)
    assert says in msg and "\n" not in msg, msg
    assert msg.startswith(str(tmp_path / "m.toml") + (f":{line}:" if line else ":")), msg
