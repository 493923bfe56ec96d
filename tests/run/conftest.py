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
