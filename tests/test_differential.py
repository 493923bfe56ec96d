"""A fixed slice of `make fuzz`: random programs (tests/fuzz/gen.py) built by gcc -O0, gcc -O2,
clang and tcc with -Werror, ticked beside the reference interpreter on random sensors and
parameter changes; every actuator of every tick agrees; a sample of them also as the on-board
AVR firmware in simavr. The seeds are fixed, so this is the same check every run; `make fuzz
FUZZ_TIME=s` runs fresh ones for longer."""
import os
import random

import pytest

from blc.driver import compile_ir
from tests.fuzz.diff import avr_missing, build, run_avr, run_diff
from tests.fuzz.gen import program

SEEDS = range(int(os.environ.get("BLC_DIFF_SEED", "7000")),
              int(os.environ.get("BLC_DIFF_SEED", "7000")) + 4)


@pytest.mark.parametrize("seed", SEEDS)
def test_random_program_agrees_with_the_interpreter(seed, tmp_path):
    path = tmp_path / "fz.bl"
    path.write_text(program(seed))
    prog, rep = compile_ir(str(path))
    assert prog is not None, rep.render()
    prog, ctrls = build(str(path), str(tmp_path))
    assert len(ctrls) >= 2  # gcc twice at least
    assert run_diff(prog, ctrls, 150, random.Random(seed)) == 150


# programs the firmware carries (31 Hz .. 5 kHz, no floats): ATmega2560, 16-bit int, avr-gcc -Os
AVR_SEEDS = [7000, 7003]


@pytest.mark.skipif(avr_missing() is not None, reason=str(avr_missing()))
@pytest.mark.parametrize("seed", AVR_SEEDS)
def test_random_program_on_the_avr_agrees_with_the_interpreter(seed, tmp_path):
    path = tmp_path / "fz.bl"
    path.write_text(program(seed))
    prog, rep = compile_ir(str(path))
    assert prog is not None, rep.render()
    assert 31 <= prog.hz <= 5000 and "f32" not in program(seed) and "f64" not in program(seed)
    assert run_avr(str(path), prog, str(tmp_path), 120, random.Random(seed)) == 120


def test_the_generator_makes_valid_and_varied_programs():
    texts = [program(s) for s in range(40)]
    assert len(set(texts)) == 40
    joined = "\n".join(texts)
    for construct in ("machine", "delayed", "suppress", "inhibit", "resolve", "module",
                      "reset", "every", "on expire", "activate", ".active", "q8_8", "fn ",
                      "[3]", "safe"):
        assert construct in joined, construct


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
