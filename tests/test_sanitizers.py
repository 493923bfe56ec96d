"""Generated C under clang's AddressSanitizer and UndefinedBehaviorSanitizer, and valgrind's
memcheck: random sensor bytes every few ticks (so out-of-range bools and enums, extreme integers,
NaN and infinities for floats), random parameter bytes now and then, and not one report."""
import glob
import os
import shutil
import subprocess

import pytest

from blc.driver import compile_ir
from blc.emit_c import emit
from tests.fuzz.diff import SAN_DRIVER

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
INC = os.path.join(ROOT, "runtime_c", "include")
# walk.bl, tripod.bl and every run-test program (tests/run/programs/)
PROGRAMS = ["controllers/walk.bl", "controllers/tripod.bl"] + sorted(
    os.path.relpath(p, ROOT) for p in glob.glob(os.path.join(ROOT, "tests", "run", "programs",
                                                            "*.bl")))
# the random stream's seed: 0 in the suite (the same bytes every run); make fuzz sets a fresh one
SEED = os.environ.get("BLC_SAN_SEED", "0")
TICKS = os.environ.get("BLC_SAN_TICKS", "20000")


def _sources(path, d):
    prog, rep = compile_ir(os.path.join(ROOT, path))
    assert prog is not None, rep.render()
    c, h = emit(prog, f"{prog.name}.h", path)
    (d / f"{prog.name}.c").write_text(c)
    (d / f"{prog.name}.h").write_text(h)
    (d / "main.c").write_text(SAN_DRIVER.format(P=prog.name))
    return [str(d / f"{prog.name}.c"), str(d / "main.c")]


def _sanitizers_link() -> bool:
    """clang is installed with its sanitizer runtime (Debian: libclang-rt-14-dev)."""
    import tempfile
    if shutil.which("clang") is None:
        return False
    with tempfile.TemporaryDirectory() as d:
        c = os.path.join(d, "m.c")
        with open(c, "w") as f:
            f.write("int main(void) { return 0; }\n")
        return subprocess.run(["clang", "-fsanitize=address,undefined", c, "-o",
                               os.path.join(d, "m")], capture_output=True).returncode == 0


@pytest.mark.skipif(not _sanitizers_link(), reason="clang or its sanitizer runtime "
                    "(libclang-rt-14-dev) is not installed")
@pytest.mark.parametrize("path", PROGRAMS)
def test_asan_ubsan_random_sensors_and_params(path, tmp_path):
    srcs = _sources(path, tmp_path)
    exe = str(tmp_path / "san")
    cmd = ["clang", "-std=c99", "-g", "-O1", "-fsanitize=address,undefined",
           "-fno-sanitize-recover=all", "-fno-omit-frame-pointer", "-I" + INC,
           "-I" + str(tmp_path), *srcs, "-o", exe]
    p = subprocess.run(cmd, capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    env = dict(os.environ, ASAN_OPTIONS="detect_leaks=1:abort_on_error=0",
               UBSAN_OPTIONS="print_stacktrace=1")
    r = subprocess.run([exe, TICKS, SEED], capture_output=True, text=True, env=env, timeout=600)
    assert r.returncode == 0 and "runtime error" not in r.stderr \
        and "Sanitizer" not in r.stderr, r.stderr[-3000:]


@pytest.mark.skipif(shutil.which("valgrind") is None, reason="valgrind is not installed")
def test_valgrind_memcheck_walk_20000_ticks(tmp_path):
    srcs = _sources("controllers/walk.bl", tmp_path)
    exe = str(tmp_path / "vg")
    p = subprocess.run(["gcc", "-std=c99", "-g", "-O1", "-I" + INC, "-I" + str(tmp_path), *srcs,
                        "-o", exe], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    r = subprocess.run(["valgrind", "--tool=memcheck", "--error-exitcode=9", "--leak-check=full",
                        "--errors-for-leak-kinds=all", exe, "20000"],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0 and "ERROR SUMMARY: 0 errors" in r.stderr, r.stderr[-3000:]
