"""BL_UNROLL=1 (bl_config.h): each instance compiled on its own instead of one loop over them;
the same ticks, with and without BL_TRACE's events."""
import pytest

from build_cache import compiled

from .conftest import PROGRAMS, ROOT
from .test_compilers import trace

PROGS = ["replicated", "wires", "suppress", "modules", "shared"]


@pytest.mark.parametrize("prog", PROGS + ["walk"])
def test_unrolled_ticks_as_rolled(prog):
    path = str(ROOT / "controllers" / "walk.bl") if prog == "walk" else str(PROGRAMS / f"{prog}.bl")
    out = {}
    for flags in ((), ("-DBL_UNROLL=1",), ("-DBL_TRACE",), ("-DBL_TRACE", "-DBL_UNROLL=1")):
        lib, man, c_path = compiled(path, cflags=flags)     # shared with test_direct.py's
        out[flags] = trace(lib, man, seed=7, n=200)
    ref = out[()]
    for flags, tr in out.items():
        assert tr == ref, flags
    if prog in ("replicated", "walk"):
        assert "#if BL_UNROLL" in open(c_path).read()
