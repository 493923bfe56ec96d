"""Section 15: the same program gives identical actuator traces with gcc, clang and tcc."""
import random
import shutil

import pytest

from blc.binding import Controller
from build_cache import compiled

from .conftest import PROGRAMS

COMPILERS = ["gcc", "clang", "tcc"]
PROGS = ["suppress", "modules", "ints", "fixed", "replicated", "timers"]


def random_sensors(c, rnd):
    """A value for every sensor in the manifest, from its type."""
    def val(t):
        k = t["kind"]
        if k == "array":
            return [val(t["elem"]) for _ in range(t["len"])]
        if k == "struct":
            return {f["name"]: val(f["type"]) for f in t["fields"]}
        if k == "bool":
            return rnd.random() < 0.5
        if k == "float":
            return rnd.uniform(-1e4, 1e4)
        name = t["name"] if k == "int" else t["storage"]
        w = int(name[1:])
        if k == "enum":
            return rnd.randrange(2)
        if rnd.random() < 0.3:                     # small values make windows and timers fire
            return rnd.randrange(0, 8) if name[0] == "u" else rnd.randrange(-8, 8)
        return rnd.randrange(0, 1 << w) if name[0] == "u" else rnd.randrange(-(1 << (w - 1)),
                                                                            1 << (w - 1))
    return {f["name"]: val(f["type"]) for f in c.man["sensors"]["fields"]}


def trace(lib, man, seed, n=300):
    c = Controller(lib, man)
    rnd = random.Random(seed)
    return [c.tick(**random_sensors(c, rnd)) for _ in range(n)]


@pytest.mark.parametrize("prog", PROGS)
def test_identical_traces(prog):
    traces = {}
    for cc in COMPILERS:
        if shutil.which(cc) is None:
            continue
        lib, man, _ = compiled(PROGRAMS / f"{prog}.bl", cc=cc)
        traces[cc] = trace(lib, man, seed=2024)
    missing = [cc for cc in COMPILERS if cc not in traces]
    if len(traces) < 2:
        pytest.skip(f"fewer than two C compilers on PATH (missing: {', '.join(missing)})")
    ref = traces[next(iter(traces))]
    for cc, tr in traces.items():
        for t, (x, y) in enumerate(zip(ref, tr)):
            assert x == y, (prog, cc, t)
    if missing:
        pytest.skip(f"compared {', '.join(traces)}; not on PATH: {', '.join(missing)}")
