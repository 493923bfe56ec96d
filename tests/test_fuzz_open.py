"""Programs make fuzz found whose C was not warning-free (tests/fuzz/open/: gcc -Wtype-limits
against an enum-literal cast and selects on a constant condition, clang -Wxor-used-as-pow on a
literal `2 ^ 1`; `--2.0` for the negation of a negative float literal; avr-gcc 5's
-Wstrict-overflow against the runtime's sat_sub(x, x) on an i16, int being 16 bits there; gcc
-Wsign-compare against `x ^ 255u` of a u8 compared, which gcc folds to a promoted `~x`): they
compile clean on gcc and clang, and on avr-gcc -Os for the ATmega2560, with -Werror."""
import glob
import os
import shutil
import subprocess

import pytest

from blc.driver import compile_ir
from blc.emit_c import emit

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
OPEN = sorted(glob.glob(os.path.join(ROOT, "tests", "fuzz", "open", "*.bl")))
STRICT = ["-std=c99", "-pedantic", "-Wall", "-Wextra", "-Werror"]


@pytest.mark.parametrize("path", OPEN, ids=os.path.basename)
def test_open_finding_compiles_clean(path, tmp_path):
    prog, rep = compile_ir(path)
    assert prog is not None, rep.render()
    c, h = emit(prog, "fz.h", "fz.bl")
    (tmp_path / "fz.c").write_text(c)
    (tmp_path / "fz.h").write_text(h)
    for cc, flags in (("gcc", []), ("clang", []), ("avr-gcc", ["-mmcu=atmega2560", "-Os"])):
        if shutil.which(cc):
            p = subprocess.run([cc, *STRICT, *flags,
                                "-I" + os.path.join(ROOT, "runtime_c", "include"),
                                "-c", "fz.c", "-o", f"fz-{cc}.o"], cwd=tmp_path,
                               capture_output=True, text=True)
            assert p.returncode == 0, (cc, p.stderr)
