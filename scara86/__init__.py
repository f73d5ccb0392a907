"""scara86: a cycle-level emulator of a 1980s SCARA robot controller.

The code lives in the repository's top folders (emulator/, sim/, tools/)
and is imported as scara86.emulator, scara86.sim and scara86.tools, so
that an installed scara86 takes no top-level names that other packages
use.  A wheel installs those folders inside this package; in a checkout
they stand beside it, and this package's search path reaches them there.
"""
import os

_HERE = os.path.dirname(os.path.abspath(__file__))
_CHECKOUT = os.path.dirname(_HERE)

if not os.path.isdir(os.path.join(_HERE, "emulator")) and os.path.isdir(os.path.join(_CHECKOUT, "emulator")):
    __path__.append(_CHECKOUT)    # noqa: F821  (a package's own search path)
