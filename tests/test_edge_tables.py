"""Tables of operations on the edge values of their types, ticked in the reference interpreter
and in the C (gcc -O0, gcc -O2, clang, tcc; a part on the AVR in simavr): float conversions to
every integer, fixed-point and bool type (NaN, infinities, signed zeros, subnormals, each
limit and the values either side of it), integer and fixed-point arithmetic and builtins, and
division by constants (blc's C divides by a multiply where it can, tests/test_div_const.py).
Random programs (tests/test_differential.py) rarely meet these values together; here every
one of them does, with every operation."""
import itertools
import math
import random

import pytest

from blc.driver import compile_ir
from blc.interp import Interpreter, f32
from tests.fuzz.diff import avr_missing, build, run_avr, same

INTS = {"i8": (-128, 127), "u8": (0, 255), "i16": (-32768, 32767), "u16": (0, 65535),
        "i32": (-2**31, 2**31 - 1), "u32": (0, 2**32 - 1), "i64": (-2**63, 2**63 - 1),
        "u64": (0, 2**64 - 1)}


def agree(tmp_path, text, inputs):
    """Ticks the program on each dict of sensors in both; the first actuator that differs
    fails. Returns the number of ticks."""
    path = tmp_path / "t.bl"
    path.write_text(text)
    prog, ctrls = build(str(path), str(tmp_path))
    assert len(ctrls) >= 2
    it = Interpreter(prog)
    n = 0
    for s in inputs:
        want = it.tick(s)
        for name, c in ctrls:
            got = c.tick(**s)
            for a in want:
                assert same(want[a], got[a]), (name, a, s, want[a], got[a])
        n += 1
    return n


def program(name, behaviors):
    """behaviors: [(behavior, {input: type}, [(type, expression)])]: each expression sent on an
    output of its own, wired to an actuator of its own; each input from a sensor of its own."""
    head, body, wires, k = [f"program {name};"], [], [], 0
    for b, ins, exprs in behaviors:
        for i, t in ins.items():
            head.append(f"sensor {b}_{i}: {t};")
            wires.append(f"wire {b}_{i} -> {b}.{i};")
        outs, sends = [], []
        for t, e in exprs:
            head.append(f"actuator r{k}: {t};")
            outs.append(f"out r{k}: {t};")
            sends.append(f"send r{k}({e});")
            wires.append(f"wire {b}.r{k} -> r{k};")
            k += 1
        body.append(f"behavior {b} {{ " + " ".join(f"in {i}: {t};" for i, t in ins.items())
                    + " " + " ".join(outs) + " always { " + " ".join(sends) + " } }")
    return "\n".join(head + body + wires) + "\n"


# ---- float conversions ----------------------------------------------------------------------
TARGETS = list(INTS) + ["q8_8", "q1_15", "q16_16", "q24_8", "f32", "bool"]
FLOATS = [0.0, -0.0, math.nan, math.inf, -math.inf, 0.5, -0.5, 0.99999, -0.99999, 1.5, -1.5,
          127.5, 128.0, -128.0, -128.5, -129.0, 255.9, 256.0, 32767.99, 32768.0, -32768.5,
          65535.5, 65536.0, 2147483647.0, 2147483647.5, 2147483648.0, -2147483648.0,
          -2147483649.0, 4294967295.0, 4294967296.0, 9.223372036854775e18, 2.0**63, -2.0**63,
          -9.3e18, 1.844674407370955e19, 2.0**64, 1e30, -1e30, 1e-40, 5e-324, 0.999969482421875,
          0.9999847412109375, -1.0, 1.0, 0.00390625, 0.001953125, -0.001953125,
          8388607.99609375, 8388608.0, -8388608.0, -8388608.00390625, 32767.9999847412,
          3.4028234663852886e38]


def test_float_conversions_at_the_edges_agree(tmp_path):
    exprs = []
    for x in ("d", "f"):
        for t in TARGETS:
            exprs.append((t, f"{x} != 0.0" if t == "bool" else f"{x} as {t}"))
    text = program("cv", [("B", {"d": "f64", "f": "f32"}, exprs)])
    inputs = [{"B_d": v, "B_f": f32(min(w, 3.4e38) if math.isfinite(w) else w)}
              for v, w in zip(FLOATS, FLOATS[7:] + FLOATS[:7])]
    inputs += [{"B_d": v, "B_f": f32(v) if abs(v) < 3.4e38 or not math.isfinite(v) else -0.0}
               for v in FLOATS]
    assert agree(tmp_path, text, inputs) == 2 * len(FLOATS)


# ---- integer and fixed-point operations --------------------------------------------------------
OPS = ["a * b", "a / b", "a + b", "a - b", "sat_add(a, b)", "sat_sub(a, b)", "abs(a)", "-a",
       "min(a, b)", "max(a, b)", "clamp(a, b, a)", "a % b", "a >> 3", "a << 5", "a >> 31",
       "(a as q8_8)", "(a as i16)", "(a as f32)", "(a as q16_16)", "(a as u8)"]
STORAGE = {"q8_8": "i16", "q1_15": "i16", "q16_16": "i32", "q24_8": "i32"}


def _ops(t):
    out = []
    for op in OPS:
        if t in STORAGE and ("%" in op or "<<" in op or ">>" in op):
            continue
        if t.startswith("u") and (op.startswith("abs") or op == "-a"):
            continue
        cast = op.startswith("(a as ")
        out.append((op[6:-1] if cast else t, op))
    return out


def _edges(t):
    lo, hi = INTS[STORAGE.get(t, t)]
    return sorted({max(lo, min(hi, v)) for v in (lo, hi, lo + 1, hi - 1, 0, 1, -1, 2, 3, 255,
                                                  256, -256, 1 << 8, 1 << 15, hi // 2)})


def _ops_program(types):
    return program("fx", [(f"B{t}", {"a": t, "b": t}, _ops(t)) for t in types])


def _ops_inputs(types, n, seed):
    rnd = random.Random(seed)
    return [{f"B{t}_{x}": rnd.choice(_edges(t)) for t in types for x in "ab"}
            for _ in range(n)]


OPS_TYPES = ["q8_8", "q1_15", "q16_16", "q24_8", "i8", "u16", "i32", "u32", "i64", "u64"]


def test_integer_and_fixed_point_operations_at_the_edges_agree(tmp_path):
    assert agree(tmp_path, _ops_program(OPS_TYPES), _ops_inputs(OPS_TYPES, 400, 0)) == 400


# ---- division by constants ------------------------------------------------------------------
DIVISORS = [1, -1, 2, 3, 5, 7, 10, -3, -7, 100, 127, -128, 255, 256, 641, 1000, 65535, 65537,
            6700417, 3 << 30, -2147483648, 1 << 33, -(1 << 40), 2**63 - 1, 2**64 - 1]


def _div_program(types, divisors):
    behs = []
    for t in types:
        lo, hi = INTS[t]
        behs.append((f"B{t}", {"x": t}, [(t, f"x {op} {d}") for d in divisors
                                          if lo <= d <= hi for op in "/%"]))
    return program("dv", behs)


def _div_inputs(types, n, seed):
    rnd = random.Random(seed)
    out = []
    for _ in range(n):
        s = {}
        for t in types:
            lo, hi = INTS[t]
            s[f"B{t}_x"] = rnd.choice([lo, hi, lo + 1, hi - 1, 0, 1, max(lo, -1), hi // 2,
                                       hi // 3, lo // 7, rnd.randint(lo, hi),
                                       rnd.randint(max(lo, -1000), min(hi, 1000))])
        out.append(s)
    return out


def test_division_by_constants_at_the_edges_agrees(tmp_path):
    assert agree(tmp_path, _div_program(list(INTS), DIVISORS),
                 _div_inputs(list(INTS), 500, 1)) == 500


# ---- the AVR: 16-bit int, avr-libc's binary32 float, libgcc's 64-bit division ---------------
@pytest.mark.skipif(avr_missing() is not None, reason=str(avr_missing()))
@pytest.mark.parametrize("which", ["ops", "div", "f32"])
def test_edge_tables_on_the_avr(tmp_path, which):
    if which == "ops":
        text = _ops_program(["q1_15", "q24_8", "i16", "i64", "u64"])
    elif which == "div":
        text = _div_program(["i16", "u32", "i64", "u64"], [3, 7, -7, 10, 641, 65537, -128,
                                                           1 << 33, 6700417, 2**64 - 1])
    else:
        text = program("cf", [("B", {"f": "f32", "g": "f32"},
                               [(t, "f != 0.0" if t == "bool" else f"f as {t}")
                                for t in TARGETS if t != "f32"]
                               + [("f32", "f * g"), ("f32", "f / g"), ("f32", "f * 1.0e-40"),
                                  ("f32", "f * 3.0e38"), ("f32", "f + g * f - g")])])
    path = tmp_path / "t.bl"
    path.write_text(text)
    prog, rep = compile_ir(str(path))
    assert prog is not None, rep.render()
    # random sensors, their limits and (floats) NaN, infinities and zeros among them
    assert run_avr(str(path), prog, str(tmp_path), 60, random.Random(5)) == 60


def test_the_tables_cover_what_they_say():
    text = _ops_program(OPS_TYPES) + _div_program(list(INTS), DIVISORS)
    for needle in ("a * b", "sat_sub(a, b)", "(a as f32)", "x / 641", "x % -2147483648",
                   "x / 18446744073709551615"):
        assert needle in text, needle
    assert len(list(itertools.chain(*(_ops(t) for t in OPS_TYPES)))) > 150
