"""Section 5.2 and 5.4: integer arithmetic on every integer type, modelled from the spec."""
import random

import pytest

INTS = ["i8", "i16", "i32", "i64", "u8", "u16", "u32", "u64"]


def info(t):
    w = int(t[1:])
    signed = t[0] == "i"
    lo, hi = (-(1 << (w - 1)), (1 << (w - 1)) - 1) if signed else (0, (1 << w) - 1)
    return w, signed, lo, hi


def wrap(x, t):
    w, signed, lo, _ = info(t)
    x &= (1 << w) - 1
    return x - (1 << w) if signed and x > (lo * -1) - 1 else x


def tdiv(a, b):
    q = abs(a) // abs(b)
    return q if (a >= 0) == (b >= 0) else -q


def ops(t, a, b, c, n):
    w, signed, lo, hi = info(t)
    div = 0 if b == 0 else wrap(tdiv(a, b), t)
    mod = a if b == 0 else a - tdiv(a, b) * b
    shl = 0 if n >= w else wrap(a << n, t)
    shr = (-1 if a < 0 else 0) if n >= w else a >> n
    clamp = b if a < b else (c if a > c else a)
    r = [wrap(a + b, t), wrap(a - b, t), wrap(a * b, t), div, wrap(mod, t), shl, shr,
         wrap(a & b, t), wrap(a | b, t), wrap(a ^ b, t), wrap(~a, t),
         max(lo, min(hi, a + b)), max(lo, min(hi, a - b)), min(a, b), max(a, b), clamp]
    if signed:
        r += [wrap(-a, t), wrap(abs(a), t)]
    cmp = [a < b, a <= b, a == b, a != b, a > b, a >= b]
    cv = {f"to_{u}": wrap(a, u) for u in INTS}
    cv["to_bool"] = a != 0
    return r, cmp, cv


def edge_values(t):
    w, signed, lo, hi = info(t)
    v = {0, 1, 2, 3, 5, 7, hi, hi - 1, lo, lo + 1, (hi >> 1), 100 % (hi + 1)}
    if signed:
        v |= {-1, -2, -3, -5, -7, -100 if lo <= -100 else lo}
    return sorted(v)


def cases(t, rnd):
    w, signed, lo, hi = info(t)
    ev = edge_values(t)
    out = [(a, b, ev[(i * 7) % len(ev)]) for i, a in enumerate(ev) for b in ev]
    for _ in range(300):
        out.append(tuple(rnd.choice([rnd.randint(lo, hi), rnd.choice(ev),
                                     rnd.randint(-20, 20) if signed else rnd.randint(0, 20)])
                         for _ in range(3)))
    return [(wrap(a, t), wrap(b, t), wrap(c, t)) for a, b, c in out]


SHIFTS = [0, 1, 2, 3, 7, 8, 9, 15, 16, 17, 31, 32, 33, 63, 64, 65, 200, 255]


@pytest.fixture(scope="module")
def ints(build):
    return build("ints")


@pytest.mark.parametrize("t", INTS)
def test_integer_ops(ints, t):
    rnd = random.Random(hash(t) & 0xFFFF)
    for k, (a, b, c) in enumerate(cases(t, rnd)):
        n = SHIFTS[k % len(SHIFTS)]
        out = ints.tick(n=n, **{f"a_{t}": a, f"b_{t}": b, f"c_{t}": c})
        r, cmp, cv = ops(t, a, b, c, n)
        assert out[f"r_{t}"] == r, (t, a, b, c, n)
        assert out[f"cmp_{t}"] == cmp, (t, a, b)
        assert out[f"cv_{t}"] == cv, (t, a)


def test_spec_examples(ints):
    out = ints.tick(n=1, a_i16=32767, b_i16=1, c_i16=0)["r_i16"]
    assert out[0] == -32768                                # 32767 + 1 wraps
    out = ints.tick(n=1, a_i8=-5, b_i8=0, c_i8=0)["r_i8"]
    assert out[6] == -3 and out[3] == 0 and out[4] == -5   # -5 >> 1, x / 0, x % 0
    out = ints.tick(n=8, a_i8=-128, b_i8=-1, c_i8=0)["r_i8"]
    assert out[3] == -128 and out[4] == 0                  # MIN / -1, x % -1
    assert out[6] == -1 and out[5] == 0                    # counts >= width
    assert out[17] == -128                                 # abs(-128 as i8)
    assert out[11] == -128 and out[12] == -127             # sat_add(-128, -1), sat_sub(-128, -1)
    out = ints.tick(n=0, a_i64=-(2**63), b_i64=-1, c_i64=0)["r_i64"]
    assert out[3] == -(2**63) and out[4] == 0 and out[16] == -(2**63)
    out = ints.tick(a_u8=200, b_u8=100, c_u8=0)["r_u8"]
    assert out[0] == 44 and out[11] == 255 and out[1] == 100
    out = ints.tick(a_u8=100, b_u8=200, c_u8=0)["r_u8"]
    assert out[1] == 156 and out[12] == 0
