"""Run tests: BL programs compiled to C, built as shared libraries, stepped through ctypes."""
import os
import pathlib
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parent.parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from blc.binding import Controller  # noqa: E402
from build_cache import compiled  # noqa: E402

PROGRAMS = pathlib.Path(__file__).resolve().parent / "programs"

_built = {}


@pytest.fixture(scope="session")
def build():
    """build(name, cc='gcc') -> a fresh Controller of tests/run/programs/NAME.bl (built once)."""
    def get(name, cc="gcc"):
        key = (name, cc)
        if key not in _built:
            try:
                lib, man, _c = compiled(PROGRAMS / f"{name}.bl", cc=cc)
                _built[key] = (lib, man)
            except Exception as e:  # remember the failure: every test of the program reports it
                _built[key] = e
        got = _built[key]
        if isinstance(got, Exception):
            raise got
        return Controller(*got)
    return get


def trace(c, name, steps):
    """Tick once per entry of steps (a dict of sensors each), the actuator `name` after each."""
    return [c.tick(**s)[name] for s in steps]


class WithInterpreter:
    """A Controller that the reference interpreter (blc/interp.py) follows: every tick runs in
    both, on the sensors the C reads (its sensor struct, read back) and the same parameters, and
    every actuator must agree (bit for bit, but for a NaN's sign and payload). So a test written
    against the C holds the interpreter, the executable form of docs/language.md, to it too."""

    def __init__(self, c: Controller, bl_path: str):
        from blc.driver import compile_ir
        from blc.interp import Interpreter
        prog, rep = compile_ir(bl_path)
        assert prog is not None, rep.render()
        self.c, self.it = c, Interpreter(prog)
        self.ticks = 0

    def __getattr__(self, name):
        return getattr(self.c, name)

    def set_param(self, name, value):
        self.c.set_param(name, value)
        self.it.params[name] = self.c.get_param(name)

    def tick(self, **sensors) -> dict:
        from blc.binding import to_py
        from tests.fuzz.diff import same
        got = self.c.tick(**sensors)
        read = {n: to_py(getattr(self.c.sensors, n), t) for n, t in self.c._sf.items()}
        want = self.it.tick(read)
        for a in want:
            assert same(want[a], got[a]), \
                f"tick {self.ticks}, actuator `{a}`: interpreter {want[a]!r}, C {got[a]!r}"
        self.ticks += 1
        return got
