"""Section 12: suppression and inhibition windows on input ports, output ports, actuators."""
import random

import pytest


def w16(x):
    return (x + 2**15) % 2**16 - 2**15


class Node:
    """One node exactly as section 12 describes it."""

    def __init__(self, kind, d, ctl, delayed=False):
        self.kind, self.d, self.ctl, self.delayed = kind, d, ctl, delayed
        self.count = 0
        self.pending = None

    def apply(self, msgs, stream, d=None):
        m = msgs[self.ctl]
        if self.delayed:
            m, self.pending = self.pending, m
        if m is not None:
            self.count = max(self.d if d is None else d, 1)
        if self.count > 0:
            self.count -= 1
            return m if self.kind == "S" else None
        return stream


def chains():
    return {
        "y1": [Node("S", 3, 0)], "y2": [Node("I", 3, 1)], "y3": [Node("S", 3, 2)],
        "y4": [Node("I", 2, 3)], "y5": [Node("S", None, 4)], "y6": [Node("I", 3, 5)],
        "y7": [Node("S", 2, 6), Node("S", 4, 7)], "y8": [Node("I", 3, 6), Node("S", 1, 7)],
        "y9": [Node("S", 1, 7), Node("I", 3, 6)], "y10": [Node("S", 2, 0, delayed=True)],
        "y11": [Node("S", 0, 1)],
    }


class Model:
    def __init__(self):
        self.ch = chains()
        self.val = {k: -9 for k in self.ch}
        self.val["y1"] = self.val["y2"] = -1
        self.val["y3r"] = self.val["y4r"] = -9
        self.fresh = {}

    def tick(self, s, ctl, cv, dwin=3):
        msgs = [w16(cv + 1000 * j) if ctl >> j & 1 else None for j in range(8)]
        for k, nodes in self.ch.items():
            x = s
            for n in nodes:
                x = n.apply(msgs, x, dwin if n.d is None else None)
            if x is not None:
                self.val[k] = x
                if k in ("y3", "y4"):
                    self.val[k + "r"] = x
            if k in ("y1", "y2", "y3", "y4"):
                self.fresh[k] = x is not None
        return dict(self.val)


@pytest.fixture(scope="module")
def sup(build):
    return lambda: build("suppress")


def run(c, ctl_ticks, n, bit, **extra):
    """n ticks with s = t, cv = 500 + t, and controller `bit` sending in ctl_ticks."""
    return [c.tick(s=t, cv=500 + t, ctl=(1 << bit) if t in ctl_ticks else 0, **extra)
            for t in range(n)]


def test_input_port_suppression_by_hand(sup):
    out = run(sup(), {2, 4, 9}, 14, 0)
    # 2: opens (3 ticks: 2,3,4); 4: refreshes (4,5,6); closed again at 7 = 4 + 3; 9: 9,10,11
    assert [o["y1"] for o in out] == [0, 1, 502, 502, 504, 504, 504, 7, 8, 509, 509, 509, 12, 13]
    assert [o["f1"] for o in out] == [1, 1, 1, 0, 1, 0, 0, 1, 1, 1, 0, 0, 1, 1]


def test_input_port_inhibition_by_hand(sup):
    out = run(sup(), {0, 5, 6}, 12, 1)
    # 0: ticks 0,1,2 blocked, the port keeps its initial -1; 5 and 6: 5..8 blocked
    assert [o["y2"] for o in out] == [-1, -1, -1, 3, 4, 4, 4, 4, 4, 9, 10, 11]
    assert [o["f2"] for o in out] == [0, 0, 0, 1, 1, 0, 0, 0, 0, 1, 1, 1]


def test_output_port_suppression_every_destination(sup):
    out = run(sup(), {1}, 7, 2)
    assert [o["y3"] for o in out] == [0, 2501, 2501, 2501, 4, 5, 6]
    assert [o["y3r"] for o in out] == [0, 2501, 2501, 2501, 4, 5, 6]
    assert [o["f3"] for o in out] == [1, 1, 0, 0, 1, 1, 1]


def test_output_port_inhibition(sup):
    out = run(sup(), {3}, 8, 3)
    assert [o["y4"] for o in out] == [0, 1, 2, 2, 2, 5, 6, 7]
    assert [o["y4r"] for o in out] == [0, 1, 2, 2, 2, 5, 6, 7]
    assert [o["f4"] for o in out] == [1, 1, 1, 0, 0, 1, 1, 1]


def test_actuator_suppression_window_from_parameter(sup):
    c = sup()
    out = run(c, {1}, 6, 4)
    assert [o["y5"] for o in out] == [0, 4501, 4501, 4501, 4, 5]
    c.set_param("dwin", 5)
    o = [c.tick(s=t, cv=500 + t, ctl=16 if t == 10 else 0)["y5"] for t in range(10, 17)]
    assert o == [4510, 4510, 4510, 4510, 4510, 15, 16]
    # the length is read when the window opens: changing it later does not shorten it
    seq = []
    for t in range(20, 29):
        if t == 21:
            c.set_param("dwin", 1)
        seq.append(c.tick(s=t, cv=500 + t, ctl=16 if t in (20, 26) else 0)["y5"])
    assert seq == [4520, 4520, 4520, 4520, 4520, 25, 4526, 27, 28]
    c.set_param("dwin", -4)       # below 1 counts as 1
    assert [c.tick(s=t, cv=500 + t, ctl=16 if t == 30 else 0)["y5"] for t in (30, 31)] == [4530, 31]


def test_actuator_inhibition_ms_rounds_up(sup):
    out = run(sup(), {0, 6}, 11, 5)
    # 25 ms at 100 Hz is 3 ticks; at tick 0 the actuator keeps its initial value
    assert [o["y6"] for o in out] == [-9, -9, -9, 3, 4, 5, 5, 5, 5, 9, 10]


def test_two_suppressors_later_dominates(sup):
    c = sup()
    # Ctl[6] -> 6000+cv for 2 ticks, then Ctl[7] -> 7000+cv for 4 ticks (nearest the actuator)
    plan = {0: 0, 1: 64, 2: 0, 3: 0, 4: 128, 5: 64, 6: 0, 7: 0, 8: 0, 9: 192, 10: 0, 11: 0,
            12: 0, 13: 0, 14: 0}
    got = [c.tick(s=t, cv=t, ctl=plan[t])["y7"] for t in range(15)]
    assert got == [0, 6001, 6001, 3, 7004, 7004, 7004, 7004, 8, 7009, 7009, 7009, 7009, 13, 14]


def test_inhibit_then_suppress_and_reverse(sup):
    c = sup()
    plan = {1: 64, 2: 128, 6: 192, 9: 128}
    got = [c.tick(s=t, cv=t, ctl=plan.get(t, 0)) for t in range(12)]
    # y8: inhibit(Ctl6, 3) then suppress(Ctl7, 1): Ctl7's messages pass through the inhibition
    assert [o["y8"] for o in got] == [0, 0, 7002, 7002, 4, 5, 7006, 7006, 7006, 7009, 10, 11]
    # y9: suppress(Ctl7, 1) then inhibit(Ctl6, 3): the inhibition blocks the suppressor too
    assert [o["y9"] for o in got] == [0, 0, 0, 0, 4, 5, 5, 5, 5, 7009, 10, 11]


def test_delayed_node_and_zero_length(sup):
    c = sup()
    got = [c.tick(s=t, cv=t, ctl=3 if t in (2, 7) else 0) for t in range(11)]
    # delayed: the message of tick 2 opens the window at tick 3 (ticks 3 and 4)
    assert [o["y10"] for o in got] == [0, 1, 2, 2, 2, 5, 6, 7, 7, 7, 10]
    assert [o["y11"] for o in got] == [0, 1, 1002, 3, 4, 5, 6, 1007, 8, 9, 10]


def test_random_against_the_model(sup):
    c = sup()
    m = Model()
    rnd = random.Random(7)
    dwin = 3
    for t in range(800):
        if t % 97 == 50:
            dwin = rnd.randrange(-1, 6)
            c.set_param("dwin", dwin)
        ctl = 0
        for j in range(8):
            if rnd.random() < 0.12:
                ctl |= 1 << j
        s, cv = rnd.randrange(-32768, 32768), rnd.randrange(-3000, 3000)
        out = c.tick(s=s, ctl=ctl, cv=cv)
        exp = m.tick(s, ctl, cv, dwin)
        assert {k: out[k] for k in exp} == exp, t
        assert [out[f] for f in ("f1", "f2", "f3", "f4")] == \
            [m.fresh[k] for k in ("y1", "y2", "y3", "y4")], t
