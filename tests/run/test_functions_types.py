"""Section 6 (functions, statements, run-time array indices) and section 4 (enums, structs,
arrays, aliases)."""
import pytest

LEGS = [{"alpha": 1, "beta": 2}, {"alpha": 3, "beta": 4}, {"alpha": 5, "beta": 6}]


@pytest.fixture(scope="module")
def fn(build):
    return lambda: build("functions")


def test_functions_by_hand(fn):
    c = fn()
    out = c.tick(x=5, k=2, g=1, legs=LEGS)
    assert out["sq"] == 25
    assert out["sumsq"] == 0 + 1 + 4 + 9 + 16          # early return from inside the loop
    assert out["neg"] == 1
    assert out["cl"] == 5
    assert out["nest"] == 72                            # twice(square(add1(5))) = 37 + 37 - 2
    assert out["comp"] == [7, 4, 8, 4, 4, 0, 12, 9, 36, 18]
    assert out["byval"] == [5, 99]                      # the caller's array is not changed
    assert out["cst"] == [-3, 0, -7, 9]
    assert out["rd"] == 3 and out["wr"] == [1, 2, 5, 4]
    assert out["pose"] == {"alpha": 6, "beta": -5}
    assert (out["gait"], out["gnum"], out["isr"]) == (2, 1, True)
    assert out["sumb"] == 21 and out["rep"] == [7, 7, 7]
    assert out["seq"] == [0, 10, 1, 30]


def test_out_of_range_index_reads_zero_write_ignored(fn):
    c = fn()
    c.tick(x=5, k=2, g=0, legs=LEGS)
    out = c.tick(x=8, k=9, g=0, legs=LEGS)
    assert out["rd"] == 0 and out["wr"] == [1, 2, 5, 4]
    assert out["pose"] == {"alpha": 0, "beta": 0}       # legs[9]: a zero Pose
    assert out["seq"] == [0, 10, 20, 30]
    out = c.tick(x=8, k=255, g=2, legs=LEGS)
    assert out["rd"] == 0 and out["wr"] == [1, 2, 5, 4]
    assert (out["gait"], out["gnum"], out["isr"]) == (0, 2, False)
    out = c.tick(x=-1, k=3, g=0, legs=LEGS)
    assert out["rd"] == 4 and out["wr"] == [1, 2, 5, -1]
    assert out["pose"] == {"alpha": 0, "beta": 0} and out["seq"] == [0, 10, 20, 1]


def test_parameter_in_a_function_and_negative_loops(fn):
    c = fn()
    assert c.tick(x=-200, k=0, g=0, legs=LEGS)["cl"] == -120
    out = c.tick(x=200, k=0, g=0, legs=LEGS)
    assert out["cl"] == 120 and out["sumsq"] == 285      # all ten squares
    assert c.tick(x=-200, k=0, g=0, legs=LEGS)["sumsq"] == 0
    c.set_param("step_len", 50)
    assert c.tick(x=200, k=0, g=0, legs=LEGS)["cl"] == 50
    assert c.tick(x=-7, k=0, g=0, legs=LEGS)["neg"] == 0


def w16(v):
    return (v + 2**15) % 2**16 - 2**15


def tdiv(a, b):
    if b == 0:
        return 0
    q = abs(a) // abs(b)
    return w16(q if (a >= 0) == (b >= 0) else -q)


def tmod(a, b):
    return a if b == 0 else w16(a - tdiv(a, b) * b) if not (b == -1) else 0


def compound(a, b):
    r = []
    v = w16(a + b); r.append(v)
    v = w16(v - 3); r.append(v)
    v = w16(v * b); r.append(v)
    v = tdiv(v, 2); r.append(v)
    v = tmod(v, 7); r.append(v)
    v = a & b; r.append(w16(v))
    v = w16(v | 12); r.append(v)
    v = w16(v ^ a); r.append(v)
    v = w16(v << 2); r.append(v)
    v = v >> 1; r.append(v)
    return r


def test_compound_assignments(fn):
    c = fn()
    for x in [-32768, -200, -1, 0, 3, 77, 32767, 12345]:
        for k in [0, 1, 2, 3, 7, 255]:
            out = c.tick(x=x, k=k, g=0, legs=LEGS)
            assert out["comp"] == compound(x, k), (x, k)
