"""Sections 5.3-5.5: fixed point (raw counts in and out) and floats."""
import math
import random
import struct

import pytest

FIXED = {"q4_4": (4, 4), "q8_8": (8, 8), "q1_15": (1, 15), "q16_16": (16, 16), "q24_8": (24, 8)}


def wrapw(x, w):
    x &= (1 << w) - 1
    return x - (1 << w) if x >= 1 << (w - 1) else x


def tdiv(a, b):
    q = abs(a) // abs(b)
    return q if (a >= 0) == (b >= 0) else -q


def fx_to(a, f_from, target):
    """fixed -> fixed: the count shifted to the new F (floor), wrapped."""
    i, f = FIXED[target]
    v = a << (f - f_from) if f >= f_from else a >> (f_from - f)
    return wrapw(v, i + f)


def float_to_count(x, f, w, signed=True):
    if math.isnan(x):
        return 0
    lo, hi = (-(1 << (w - 1)), (1 << (w - 1)) - 1) if signed else (0, (1 << w) - 1)
    if math.isinf(x):
        return hi if x > 0 else lo
    return max(lo, min(hi, math.trunc(x * 2 ** f)))


def fixed_model(t, a, b, c, i, fl):
    I, F = FIXED[t]
    w = I + F
    lo, hi = -(1 << (w - 1)), (1 << (w - 1)) - 1
    r = [wrapw(a + b, w), wrapw(a - b, w), wrapw((a * b) >> F, w),
         0 if b == 0 else wrapw(tdiv(a << F, b), w), min(a, b), max(a, b),
         b if a < b else (c if a > c else a),
         max(lo, min(hi, a + b)), max(lo, min(hi, a - b)), wrapw(abs(a), w), wrapw(-a, w)]
    cv = {"to_i32": wrapw(a >> F, 32), "to_i8": wrapw(a >> F, 8), "to_u8": (a >> F) & 0xFF,
          "to_q8_8": fx_to(a, F, "q8_8"), "to_q16_16": fx_to(a, F, "q16_16"),
          "to_q1_15": fx_to(a, F, "q1_15"), "to_q4_4": fx_to(a, F, "q4_4"),
          "to_f64": a / 2 ** F}
    fi = [wrapw(i << F, w), float_to_count(fl, F, w)]
    return r, [a < b, a == b, a >= b], cv, fi


@pytest.fixture(scope="module")
def fx(build):
    return build("fixed")


def test_literals_round_to_nearest(fx):
    out = fx.tick()
    lits = out["lits"]
    assert lits[:4] + lits[5:] == [26, -26, 384, 77, -32765]
    assert out["lit15"] == [3277, -16384, 32735]
    assert out["lit16"] == [6554, -216269, round(12345.678 * 65536)]


def test_literal_as_fixed_rounds_to_nearest(fx):
    # 5.3: "Literals convert by rounding to the nearest multiple of 2^-F: `0.1 as` a `q8_8` is
    # `26/256`." -- the expression `0.1 as q8_8`
    assert fx.tick()["lits"][4] == 26


def test_fixed_by_hand(fx):
    # q8_8: 1.5 * 2.25 = 3.375 (864); -1.5 * 0.00390625 = floor(-0.005859375 * 256) = -2 (-1.5/256)
    out = fx.tick(a_q8_8=384, b_q8_8=576, c_q8_8=0)
    assert out["r_q8_8"][2] == 864 and out["r_q8_8"][3] == 170     # 384*256/576 = 170.67 -> 170
    out = fx.tick(a_q8_8=-384, b_q8_8=1)
    assert out["r_q8_8"][2] == -2                                   # floor(-384/256)
    assert out["r_q8_8"][3] == wrapw(-384 * 256, 16)               # wraps
    assert out["cv_q8_8"]["to_i32"] == -2                           # -1.5 -> -2 (toward -inf)
    out = fx.tick(a_q8_8=-1, b_q8_8=0)
    assert out["r_q8_8"][3] == 0 and out["cv_q8_8"]["to_i32"] == -1
    # q1_15: 0.5 * 0.5 = 0.25; -1 * -1 = 1 wraps to -1
    out = fx.tick(a_q1_15=16384, b_q1_15=16384)
    assert out["r_q1_15"][2] == 8192
    out = fx.tick(a_q1_15=-32768, b_q1_15=-32768)
    assert out["r_q1_15"][2] == -32768 and out["r_q1_15"][9] == -32768  # abs wraps too
    # q16_16 products need 64 bits
    out = fx.tick(a_q16_16=300 << 16, b_q16_16=100 << 16)
    assert out["r_q16_16"][2] == 30000 << 16
    out = fx.tick(f=3.99, i=-2)
    assert out["fi_q8_8"] == [-512, 1021]                           # 3.99*256 = 1021.44
    out = fx.tick(f=-1e9)
    assert out["fi_q8_8"][1] == -32768 and out["fi_q4_4"][1] == -128
    out = fx.tick(f=float("nan"))
    assert out["fi_q16_16"][1] == 0


@pytest.mark.parametrize("t", list(FIXED))
def test_fixed_random(fx, t):
    I, F = FIXED[t]
    w = I + F
    lo, hi = -(1 << (w - 1)), (1 << (w - 1)) - 1
    rnd = random.Random(w * 100 + F)
    edge = [0, 1, -1, lo, hi, lo + 1, hi - 1, 1 << F, -(1 << F), 3 << (F - 1) if F else 3]
    for k in range(400):
        a, b, c = (rnd.choice([rnd.randint(lo, hi), rnd.choice(edge),
                               rnd.randint(-(4 << F), 4 << F)]) for _ in range(3))
        a, b, c = (wrapw(x, w) for x in (a, b, c))
        i = rnd.choice([rnd.randint(-2**31, 2**31 - 1), rnd.randint(-300, 300)])
        fl = rnd.choice([rnd.uniform(-2 ** (I + 1), 2 ** (I + 1)), rnd.uniform(-3, 3),
                         float("inf"), float("-inf"), float("nan"), -0.0, 1e30])
        out = fx.tick(i=i, f=fl, **{f"a_{t}": a, f"b_{t}": b, f"c_{t}": c})
        r, cmp, cv, fi = fixed_model(t, a, b, c, i, fl)
        assert out[f"r_{t}"] == r, (t, a, b, c)
        assert out[f"cmp_{t}"] == cmp
        assert out[f"cv_{t}"] == cv, (t, a)
        assert out[f"fi_{t}"] == fi, (t, i, fl)


def f32(x):
    return struct.unpack("f", struct.pack("f", x))[0] if math.isfinite(x) else x


def to_int(x, u):
    w = int(u[1:])
    signed = u[0] == "i"
    return float_to_count(x, 0, w, signed)


def fdiv(a, b):
    if b == 0:
        if a == 0 or math.isnan(a):
            return math.nan
        return math.copysign(math.inf, a) * math.copysign(1, b)
    return a / b


def same(x, y):
    return (math.isnan(x) and math.isnan(y)) or x == y


@pytest.fixture(scope="module")
def fl(build):
    return build("floats")


@pytest.mark.parametrize("t", ["f32", "f64"])
def test_float_basics(fl, t):
    rnd = random.Random(11)
    rd = f32 if t == "f32" else (lambda x: x)
    edge = [0.0, -0.0, 1.0, -1.0, 2.5, 0.1, 1e30, -1e30, 3.99, -3.99, 255.9, 300.0, -129.5,
            2.0 ** 40, 1e20, math.inf, -math.inf, math.nan]
    for k in range(300):
        a = rd(rnd.choice(edge + [rnd.uniform(-1e6, 1e6), rnd.uniform(-300, 300)]))
        b = rd(rnd.choice(edge + [rnd.uniform(-1e6, 1e6), rnd.uniform(-3, 3)]))
        out = fl.tick(**{f"a_{t}": a, f"b_{t}": b})
        r = out[f"r_{t}"]
        want = [rd(a + b), rd(a - b), rd(a * b), rd(fdiv(a, b))]
        with_nan = [same(x, y) for x, y in zip(r[:4], want)]
        assert all(with_nan), (t, a, b, r[:4], want)
        if not (math.isnan(a) or math.isnan(b)):
            assert r[4] == min(a, b) and r[5] == max(a, b), (a, b)
            assert out[f"cmp_{t}"] == [a < b, a == b, a != b, a >= b]
            assert r[8] == (b if a < b else (2.5 if a > 2.5 else a)), (a, b)
        if not math.isnan(a):
            assert r[6] == abs(a) and r[7] == -a
        assert out[f"ci_{t}"] == {f"to_{u}": to_int(a, u) for u in
                                  ["i8", "i16", "i32", "i64", "u8", "u16", "u32", "u64"]}, a
        assert same(out[f"cf_{t}"][0], a) and same(out[f"cf_{t}"][1], f32(a))


def test_int_to_float_nearest(fl):
    out = fl.tick(i=16777217, j=2**53 + 1)
    assert out["fromint"][0] == 16777216.0 and out["fromint64"] == [16777217.0, float(2**53)]
    out = fl.tick(i=-7, j=-(2**63))
    assert out["fromint"] == [-7.0, 0.0] and out["fromint64"] == [-7.0, -(2.0**63)]
