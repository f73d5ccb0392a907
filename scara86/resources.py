"""Where the files scara86 ships with are: the firmware's ROM images and
maps, the example programs, the servo-timing baselines, the firmware's
headers (the token table and store layout that `scara86 icode` reads).

In a checkout they are the repository's own folders; in an installed
wheel, copies inside the package (pyproject.toml's package data), so that
`scara86 demo` and `scara86 boot` work from any directory.
"""
import os

_HERE = os.path.dirname(os.path.abspath(__file__))
# A wheel holds firmware/ inside the package; a checkout beside it.
INSTALLED = os.path.isdir(os.path.join(_HERE, "firmware"))
ROOT = _HERE if INSTALLED else os.path.dirname(_HERE)

IMAGES = os.path.join(ROOT, "firmware", "images")        # main.rom, servo.rom, their maps, main.elf
FIRMWARE_SOURCE = os.path.join(ROOT, "firmware", "main")  # tokens.h, store.h
EXAMPLES = os.path.join(ROOT, "examples")
BASELINES = os.path.join(ROOT, "baselines") if INSTALLED else os.path.join(ROOT, "tests", "baselines")


def image(name: str) -> str:
    """A committed firmware image or map, by file name (main.rom, ...)."""
    return os.path.join(IMAGES, name)


def example(name: str) -> str:
    """An example program, by file name (palletize.txt, teach.txt)."""
    return os.path.join(EXAMPLES, name)


def baseline(name: str) -> str:
    """A shipped servo-timing baseline, by name (idle, motion) or file name."""
    return os.path.join(BASELINES, name if name.endswith(".json") else name + ".json")


def shipped(path: str, folder: str) -> str:
    """`path` when such a file exists; otherwise, when its last part names
    a file scara86 ships in `folder` (EXAMPLES or BASELINES), that copy, so
    that `--script examples/palletize.txt` or `--baseline motion` work from
    any directory after `pip install`; otherwise `path` as given, for the
    caller's error to name."""
    if os.path.exists(path):
        return path
    name = os.path.basename(path)
    for candidate in (os.path.join(folder, name), os.path.join(folder, name + ".json")):
        if os.path.isfile(candidate):
            return candidate
    return path
