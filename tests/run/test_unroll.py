"""BL_UNROLL=1 (bl_config.h): each instance compiled on its own instead of one loop over them;
the same ticks, with and without BL_TRACE's events."""
import pytest

from blc.binding import compile_to_library

from .conftest import PROGRAMS, ROOT
from .test_compilers import trace

PROGS = ["replicated", "wires", "suppress", "modules", "shared"]


@pytest.mark.parametrize("prog", PROGS + ["walk"])
def test_unrolled_ticks_as_rolled(prog, tmp_path):
    path = str(ROOT / "controllers" / "walk.bl") if prog == "walk" else str(PROGRAMS / f"{prog}.bl")
    out = {}
    for flags in ((), ("-DBL_UNROLL=1",), ("-DBL_TRACE",), ("-DBL_TRACE", "-DBL_UNROLL=1")):
        lib, man, c_path = compile_to_library(path, str(tmp_path / "_".join(flags or ("plain",))),
                                              cflags=flags)
        out[flags] = trace(lib, man, seed=7, n=200)
    ref = out[()]
    for flags, tr in out.items():
        assert tr == ref, flags
    if prog in ("replicated", "walk"):
        assert "#if BL_UNROLL" in open(c_path).read()
