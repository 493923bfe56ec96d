"""Golden compiler tests: each tests/golden/<case>.bl against its .ir, .stderr and .c files.

Expectations inside a case: a line containing `// ~ERROR BLxxxx` (or `~WARNING`) must carry that
diagnostic. Refresh the files with `pytest --update-golden`, then read `git diff`.
"""
import pathlib
import re
import shutil
import subprocess

import pytest

from blc import ir
from blc.driver import compile_ir
from blc.emit_c import emit

HERE = pathlib.Path(__file__).parent / "golden"
ROOT = HERE.parent.parent
CASES = sorted(HERE.glob("*.bl"))
MARK = re.compile(r"//\s*~(ERROR|WARNING)\s+(BL\d{4})")
STRICT = ["-std=c99", "-pedantic", "-Wall", "-Wextra", "-Werror"]


def _rel(p: pathlib.Path) -> str:
    return p.relative_to(ROOT).as_posix()


def _check(path: pathlib.Path, text: str, update: bool):
    if update:
        path.write_text(text)
        return
    if not path.exists():
        pytest.fail(f"{path.name} is missing: run pytest --update-golden")
    assert text == path.read_text(), f"{path.name} differs (refresh with --update-golden)"


@pytest.mark.parametrize("case", CASES, ids=[c.stem for c in CASES])
def test_golden(case, update_golden, monkeypatch):
    monkeypatch.chdir(ROOT)
    prog, rep = compile_ir(_rel(case))
    expected = set()
    for n, line in enumerate(case.read_text().splitlines(), 1):
        for kind, code in MARK.findall(line):
            expected.add((n, kind.lower(), code))
    got = {(d.span.line if d.span else 0, d.severity, d.code) for d in rep.diags}
    assert got == expected, rep.render()
    stderr = case.with_suffix(".stderr")
    if rep.diags or stderr.exists():
        _check(stderr, rep.render() + "\n", update_golden)
    ir_file = case.with_suffix(".ir")
    if prog is not None:
        _check(ir_file, ir.dump(prog), update_golden)
        c_file = case.with_suffix(".c")
        if c_file.exists() or case.stem.startswith("c_"):
            c, _h = emit(prog, f"{prog.name}.h", _rel(case))
            _check(c_file, c, update_golden)
    else:
        assert not ir_file.exists(), "a failing case has an .ir file"


C_CASES = [c for c in CASES if c.with_suffix(".ir").exists()]


@pytest.mark.parametrize("cc", ["gcc", "clang", "tcc"])
def test_golden_c_compiles_strictly(cc, tmp_path, monkeypatch):
    """Every compiling golden case's C builds warning-free under strict flags."""
    if shutil.which(cc) is None:
        pytest.skip(f"{cc} is not installed (.ci/run installs it)")
    monkeypatch.chdir(ROOT)
    for case in C_CASES:
        prog, rep = compile_ir(_rel(case))
        assert prog is not None, rep.render()
        c, h = emit(prog, f"{prog.name}.h", _rel(case))
        d = tmp_path / case.stem
        d.mkdir()
        (d / f"{prog.name}.c").write_text(c)
        (d / f"{prog.name}.h").write_text(h)
        for extra in ([], ["-DBL_TRACE"], ["-DBL_PARAMS_FIXED"], ["-DBL_PARAMS_FIXED", "-DBL_TRACE"]):
            r = subprocess.run([cc, *STRICT, *extra, "-I", str(ROOT / "runtime_c" / "include"),
                                "-c", str(d / f"{prog.name}.c"), "-o", str(d / "x.o")],
                               capture_output=True, text=True)
            assert r.returncode == 0, f"{case.name} with {cc} {extra}:\n{r.stderr}"
