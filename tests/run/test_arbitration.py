"""Section 11: priorities across many levels, and `resolve` modes."""
import random

import pytest

PY = [200, 0, 255, 50, 1, 254, 100, 2]
PR = [3, 250, 9, 128, 255, 0, 77, 4]


def winner(mask, prios):
    senders = [j for j in range(8) if mask >> j & 1]
    return 10 + max(senders, key=lambda j: prios[j]) if senders else None


@pytest.fixture(scope="module")
def arb(build):
    return lambda: build("arbitration")


def test_single_writers_in_turn(arb):
    c = arb()
    # each writer alone in its own tick, then all of them
    got = [c.tick(mask=1 << j)["y"] for j in range(8)]
    assert got == [10 + j for j in range(8)]
    assert c.tick(mask=0xFF)["y"] == 12          # priority 255 is writer 2
    assert c.tick(mask=0)["y"] == 12             # nobody sent: the actuator holds


def test_initial_value_until_first_message(arb):
    c = arb()
    assert [c.tick(mask=0)["y"] for _ in range(3)] == [99, 99, 99]
    assert c.tick(mask=0)["rx"] == 0             # R.x starts at 0 and R sends it every tick
    assert c.tick(mask=0)["lone"] == 5
    assert c.tick(mask=8)["lone"] == 13
    assert c.tick(mask=0)["lone"] == 13


def test_pairs_priority_not_index(arb):
    c = arb()
    # writer 1 (prio 0) vs writer 4 (prio 1): 4 wins; writer 6 (100) vs writer 3 (50): 6 wins
    assert c.tick(mask=0b00010010)["y"] == 14
    assert c.tick(mask=0b01001000)["y"] == 16
    assert c.tick(mask=0b00100001)["y"] == 15    # 254 beats 200
    assert c.tick(mask=0b10000010)["y"] == 17    # 2 beats 0
    # on R.x the order is PR: writer 4 (255) beats everything
    assert c.tick(mask=0b00010100)["rx"] == 14
    assert c.tick(mask=0b00100001)["rx"] == 10   # 3 beats 0


def test_random_masks_both_sinks(arb):
    c = arb()
    rnd = random.Random(1234)
    y, rx = 99, 0
    for t in range(600):
        mask = rnd.choice([0, 0, rnd.randrange(256), 1 << rnd.randrange(8)])
        out = c.tick(mask=mask)
        w = winner(mask, PY)
        if w is not None:
            y = w
        w = winner(mask, PR)
        if w is not None:
            rx = w
        assert (t, out["y"], out["rx"], out["rf"]) == (t, y, rx, mask != 0)


@pytest.fixture(scope="module")
def res(build):
    return lambda: build("resolve")


def wrap16(x):
    return (x + 2**15) % 2**16 - 2**15


def test_resolve_modes_by_hand(res):
    c = res()
    out = c.tick(m=0, v=[5, -3, 9])
    assert (out["amax"], out["amin"], out["asum"], out["aor"], out["aand"],
            out["afirst"], out["alast"], out["psum"], out["pfresh"]) == \
        (1, 2, 3, False, True, 4, 5, 0, False)
    out = c.tick(m=0b111, v=[5, -3, 9])
    assert (out["amax"], out["amin"], out["asum"], out["aor"], out["aand"]) == (9, -3, 11, True, False)
    assert (out["afirst"], out["alast"]) == (9, -3)       # wire order S[2], S[0], S[1]
    assert (out["psum"], out["pfresh"]) == (11, True)
    out = c.tick(m=0b011, v=[5, -3, 9])
    assert (out["afirst"], out["alast"], out["asum"]) == (5, -3, 2)
    out = c.tick(m=0b101, v=[30000, 0, 30000])
    assert out["asum"] == wrap16(60000) == -5536          # the wrapping sum
    assert (out["afirst"], out["alast"]) == (30000, 30000)
    out = c.tick(m=0b101, v=[1, 0, 2])
    assert (out["afirst"], out["alast"], out["aand"], out["aor"]) == (2, 1, True, True)
    out = c.tick(m=0, v=[100, 100, 100])                  # nothing: everything holds
    assert (out["amax"], out["asum"], out["afirst"], out["psum"], out["pfresh"]) == (2, 3, 2, 3, False)
    out = c.tick(m=0b010, v=[100, -1, 100])                # a lone message at the top
    assert (out["amax"], out["amin"], out["asum"], out["aor"], out["aand"]) == (-1, -1, -1, False, False)


def test_higher_priority_beats_the_resolved_group(res):
    c = res()
    assert c.tick(m=0b0111, v=[5, 6, 7])["hmax"] == 7
    assert c.tick(m=0b1111, v=[5, 6, 7])["hmax"] == -7
    assert c.tick(m=0b1000, v=[5, 6, 7])["hmax"] == -7
    assert c.tick(m=0b0001, v=[50, 6, 7])["hmax"] == 50


def test_resolve_random(res):
    c = res()
    rnd = random.Random(99)
    st = dict(amax=1, amin=2, asum=3, aor=False, aand=True, afirst=4, alast=5, psum=0, hmax=0)
    order = [2, 0, 1]
    for t in range(500):
        m = rnd.randrange(16)
        v = [rnd.choice([rnd.randrange(-32768, 32768), rnd.randrange(-3, 4)]) for _ in range(3)]
        out = c.tick(m=m, v=v)
        s = [j for j in range(3) if m >> j & 1]
        if s:
            vals = [v[j] for j in s]
            st["amax"], st["amin"] = max(vals), min(vals)
            st["asum"] = st["psum"] = wrap16(sum(vals))
            st["aor"] = any(x > 0 for x in vals)
            st["aand"] = all(x > 0 for x in vals)
            ins = [j for j in order if j in s]
            st["afirst"], st["alast"] = v[ins[0]], v[ins[-1]]
            st["hmax"] = max(vals)
        if m & 8:
            st["hmax"] = -7
        assert {k: out[k] for k in st} == st, t
        assert out["pfresh"] == bool(s)
