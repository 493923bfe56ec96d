"""A fixed slice of `make fuzz`: random programs (tests/fuzz/gen.py) built by gcc -O0, gcc -O2,
clang and tcc with -Werror, ticked beside the reference interpreter on random sensors and
parameter changes; every actuator of every tick agrees; a sample of them also as the on-board
AVR firmware in simavr. The seeds are fixed, so this is the same check every run; `make fuzz
FUZZ_TIME=s` runs fresh ones for longer."""
import os
import random
import re

import pytest

from blc.driver import compile_ir
from tests.fuzz.diff import avr_missing, build, run_avr, run_diff
from tests.fuzz.gen import program

def _accepted(text: str, tmp_path):
    """A generated program written to tmp_path and checked by blc: (its path, its IR)."""
    path = tmp_path / "fz.bl"
    path.write_text(text)
    prog, rep = compile_ir(str(path))
    assert prog is not None, rep.render()
    return path, prog


SEEDS = range(int(os.environ.get("BLC_DIFF_SEED", "7000")),
              int(os.environ.get("BLC_DIFF_SEED", "7000")) + 4)


@pytest.mark.parametrize("seed", SEEDS)
def test_random_program_agrees_with_the_interpreter(seed, tmp_path):
    path, _ = _accepted(program(seed), tmp_path)
    prog, ctrls = build(str(path), str(tmp_path))
    assert len(ctrls) >= 2  # gcc twice at least
    assert run_diff(prog, ctrls, 150, random.Random(seed)) == 150


# programs with float values (f32 and f64, or f32 alone): NaN, infinities and signed zeros
# among their sensors, compared bit for bit but for a NaN's sign and payload (section 5.5)
@pytest.mark.parametrize("seed,floats", [(7000, True), (7001, "f32"), (7003, True)])
def test_random_float_program_agrees_with_the_interpreter(seed, floats, tmp_path):
    text = program(seed, floats=floats)
    assert "f32" in text
    path = tmp_path / "fz.bl"
    path.write_text(text)
    prog, ctrls = build(str(path), str(tmp_path))
    assert len(ctrls) >= 2
    assert run_diff(prog, ctrls, 150, random.Random(seed)) == 150


# programs the firmware carries (31 Hz .. 5 kHz, no f64): ATmega2560, 16-bit int, avr-gcc -Os
AVR_SEEDS = [7000, 7003]


@pytest.mark.skipif(avr_missing() is not None, reason=str(avr_missing()))
@pytest.mark.parametrize("seed", AVR_SEEDS)
def test_random_program_on_the_avr_agrees_with_the_interpreter(seed, tmp_path):
    path, prog = _accepted(program(seed), tmp_path)
    assert 31 <= prog.hz <= 5000 and "f32" not in program(seed) and "f64" not in program(seed)
    assert run_avr(str(path), prog, str(tmp_path), 120, random.Random(seed)) == 120


@pytest.mark.skipif(avr_missing() is not None, reason=str(avr_missing()))
def test_random_f32_program_on_the_avr_agrees_with_the_interpreter(tmp_path):
    # avr-gcc's float is binary32 as the interpreter's f32 (section 5.5): bit for bit there too
    text = program(7063, floats="f32")
    assert re.search(r"^sensor \w+: f32;", text, re.M) and "f64" not in text
    assert re.search(r"^actuator \w+: f32", text, re.M)
    path = tmp_path / "fz.bl"
    path.write_text(text)
    prog, rep = compile_ir(str(path))
    assert prog is not None and 31 <= prog.hz <= 5000, rep.render()
    assert run_avr(str(path), prog, str(tmp_path), 120, random.Random(7063)) == 120


def test_the_generator_makes_valid_and_varied_programs():
    texts = [program(s) for s in range(40)]
    assert len(set(texts)) == 40
    joined = "\n".join(texts)
    for construct in ("machine", "delayed", "suppress", "inhibit", "resolve", "module",
                      "reset", "every", "on expire", "activate", ".active", "q8_8", "fn ",
                      "[3]", "safe"):
        assert construct in joined, construct
    # priorities, and suppression and inhibition on an input, an output and an actuator
    inst = r"B\d+(\[\d\])?"
    for pattern in (r" @ [1-9]", rf"^suppress {inst}\.i\d+ ", rf"^inhibit {inst}\.i\d+ ",
                    rf"^(suppress|inhibit) {inst}\.o\d+ ", r"^(suppress|inhibit) act\d+ ",
                    r"^wire \S+ -> act\d+\[\d\] ",
                    # compound shifts, a loop of a typed bound, a function with no result and
                    # a call as a statement, a constant table
                    r" <<= ", r" >>= ", r" in -?\d\.\.\(\d as [iu]\d+\) ",
                    r"^fn \w+\([^)]*\) \{", r"[{;] f\d+\(", r"^const K\d+: \["):
        assert re.search(pattern, joined, re.M), pattern


FLOAT_EDGES = """program fe at 100 hz;
sensor s: f32;
sensor d: f64;
actuator a: f32;
actuator b: f64;
actuator c: [f32; 4];
actuator r: f32 resolve max;
actuator q: f64 resolve min;
behavior B {
    in x: f32;
    in y: f64;
    out a: f32;
    out b: f64;
    out c: [f32; 4];
    always {
        send a(abs(x));
        send b(abs(y) / y);
        send c([-x, x * 0.0, clamp(x, -1.0, 1.0), min(x, 0.0)]);
    }
}
behavior C {
    in x: f32;
    in y: f64;
    out r: f32;
    out q: f64;
    always { send r(x); send q(y); }
}
behavior D {
    out r: f32;
    out q: f64;
    always { send r(0.0); send q(-0.0); }
}
wire s -> B.x;
wire d -> B.y;
wire s -> C.x;
wire d -> C.y;
wire B.a -> a;
wire B.b -> b;
wire B.c -> c;
wire C.r -> r;
wire D.r -> r;
wire C.q -> q;
wire D.q -> q;
"""


def test_float_edges_agree_bit_for_bit(tmp_path):
    # NaN, infinities and both zeros through abs, division, min/max/clamp and `resolve max`/`min`
    # (docs/language.md, sections 5.5 and 11): every non-NaN float has the same bits, zero's
    # sign included; the interpreter once folded `resolve max` the other way round (-0.0 and
    # NaN where the C, max(max(m1, m2), m3), gives 0.0)
    import math

    from blc.interp import Interpreter, f32
    from tests.fuzz.diff import same
    path = tmp_path / "fe.bl"
    path.write_text(FLOAT_EDGES)
    prog, ctrls = build(str(path), str(tmp_path))
    it = Interpreter(prog)
    for v in [-0.0, 0.0, math.nan, -math.nan, math.inf, -math.inf, -3.5, 1e-45, 2.5]:
        want = it.tick({"s": f32(v), "d": v})
        for name, c in ctrls:
            got = c.tick(s=f32(v), d=v)
            for a in want:
                assert same(want[a], got[a]), (v, name, a, want[a], got[a])
    assert not same(0.0, -0.0) and same(math.nan, -math.nan)


def _has_fma() -> bool:
    try:
        with open("/proc/cpuinfo") as f:
            return " fma " in f.read()
    except OSError:
        return False


FUSED = """program fu at 100 hz;
sensor a: f32;
sensor b: f32;
sensor c: f32;
actuator r: f32;
actuator q: f64;
behavior B {
    in a: f32;
    in b: f32;
    in c: f32;
    out r: f32;
    out q: f64;
    always {
        send r(a * b + c);
        send q((a as f64) * (b as f64) - (c as f64) * (c as f64));
    }
}
wire a -> B.a;
wire b -> B.b;
wire c -> B.c;
wire B.r -> r;
wire B.q -> q;
"""


@pytest.mark.skipif(not _has_fma(), reason="this CPU has no fused multiply-add")
def test_no_fused_multiply_add_where_the_target_has_one(tmp_path):
    # docs/language.md 5.5: each float operation rounds once. clang contracts a*b+c into one
    # fma where the target has it (-mfma) unless the C says FP_CONTRACT OFF (blc's C does, for
    # clang: about one a*b+c in four differed before, in the last bit); gcc's -std=c99 does not
    from blc.interp import Interpreter, f32
    from tests.fuzz.diff import available, same
    path = tmp_path / "fu.bl"
    path.write_text(FUSED)
    builds = available([("clang", ["-O2", "-mfma"]), ("gcc", ["-O2", "-mfma"])])
    if not builds:
        pytest.skip("neither clang nor gcc")
    prog, ctrls = build(str(path), str(tmp_path), builds)
    it, rnd = Interpreter(prog), random.Random(0)
    for _ in range(400):
        s = {n: f32(rnd.uniform(-10, 10)) for n in "abc"}
        want = it.tick(s)
        for name, c in ctrls:
            got = c.tick(**s)
            assert all(same(want[a], got[a]) for a in want), (name, s, want, got)
