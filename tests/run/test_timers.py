"""Section 8: timers, durations and units, `every`, rule order within a behavior."""
import random

import pytest

DUR = {1: 3, 4: None, 8: 2, 16: 1, 32: 1, 64: 100}   # bit -> ticks (None: the parameter)


class TimerModel:
    def __init__(self):
        self.count, self.expired, self.ne = 0, False, 0

    def tick(self, c, dur):
        fired = self.expired
        if fired:
            self.ne += 1
        before = self.count > 0
        for bit in (1, 2, 4, 8, 16, 32, 64):     # the statements' source order
            if c & bit:
                if bit == 2:
                    self.count = 0
                else:
                    d = DUR[bit] if DUR[bit] is not None else dur
                    self.count = max(d, 1)
        now = self.count > 0
        self.expired = False
        if self.count > 0:
            self.count -= 1
            self.expired = self.count == 0
        return dict(now=now, before=before, fired=fired, nexp=self.ne)


@pytest.fixture(scope="module")
def tm(build):
    return lambda: build("timers")


def run(c, plan, n):
    return [c.tick(c=plan.get(t, 0)) for t in range(n)]


def col(out, k):
    return [int(o[k]) for o in out]


def test_start_runs_d_ticks_expire_at_k_plus_d(tm):
    out = run(tm(), {2: 1}, 8)
    assert col(out, "now") == [0, 0, 1, 1, 1, 0, 0, 0]
    assert col(out, "before") == [0, 0, 0, 1, 1, 0, 0, 0]
    assert col(out, "fired") == [0, 0, 0, 0, 0, 1, 0, 0]
    assert col(out, "nexp") == [0, 0, 0, 0, 0, 1, 1, 1]


def test_restart_and_stop(tm):
    out = run(tm(), {1: 1, 3: 1, 10: 1, 11: 2}, 16)
    # restarted at 3: true 1..5, expires at 6 only; stopped at 11: false at once, no expire
    assert col(out, "now") == [0, 1, 1, 1, 1, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0]
    assert col(out, "fired") == [0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0]
    assert out[-1]["nexp"] == 1


def test_restart_in_the_expire_tick(tm):
    out = run(tm(), {0: 1, 3: 1}, 8)
    assert col(out, "now") == [1, 1, 1, 1, 1, 1, 0, 0]
    assert col(out, "before") == [0, 1, 1, 0, 1, 1, 0, 0]
    assert col(out, "fired") == [0, 0, 0, 1, 0, 0, 1, 0]


def test_units_and_short_durations(tm):
    c = tm()
    out = run(c, {0: 8}, 4)                       # 15 ms at 100 Hz: 2 ticks
    assert col(out, "now") == [1, 1, 0, 0] and col(out, "fired") == [0, 0, 1, 0]
    for bit in (16, 32):                          # 0 ticks and -5 ticks: 1 tick
        out = run(c, {0: bit}, 3)
        assert col(out, "now") == [1, 0, 0] and col(out, "fired") == [0, 1, 0]
    out = run(c, {0: 64}, 102)                    # 1 s: 100 ticks
    assert col(out, "now") == [1] * 100 + [0, 0]
    assert col(out, "fired") == [0] * 100 + [1, 0]


def test_duration_from_parameter(tm):
    c = tm()
    out = run(c, {0: 4}, 6)
    assert col(out, "now") == [1, 1, 1, 1, 0, 0]
    c.set_param("dur", 6)
    out = run(c, {0: 4, 2: 0}, 8)
    assert col(out, "now") == [1] * 6 + [0, 0]
    c.set_param("dur", -2)
    out = run(c, {0: 4}, 2)
    assert col(out, "now") == [1, 0]


def test_timer_random_against_model(tm):
    c = tm()
    m = TimerModel()
    rnd = random.Random(5)
    dur = 4
    for t in range(1500):
        if t % 50 == 0:
            dur = rnd.randrange(-2, 8)
            c.set_param("dur", dur)
        cmd = 0 if rnd.random() < 0.7 else rnd.choice([1, 2, 4, 8, 16, 32, 1 | 2, 2 | 4, 64])
        out = c.tick(c=cmd)
        exp = m.tick(cmd, dur)
        assert {k: out[k] for k in exp} == exp, t


def test_every(tm):
    c = tm()
    out = [c.tick() for _ in range(10)]
    assert col(out, "e3") == [1, 0, 0, 1, 0, 0, 1, 0, 0, 1]
    assert col(out, "ems") == col(out, "e3")                  # 25 ms: 3 ticks
    assert col(out, "epar") == [1, 0, 0, 0, 1, 0, 0, 0, 1, 0]
    assert col(out, "e1") == [1] * 10
    c.set_param("edur", 5)                                    # read every tick
    out = [c.tick() for _ in range(6)]                        # ticks 10..15
    assert col(out, "epar") == [1, 0, 0, 0, 0, 1]
    c.set_param("edur", 3)
    out = [c.tick() for _ in range(6)]                        # ticks 16..21
    assert col(out, "epar") == [0, 0, 1, 0, 0, 1]


def test_rule_order_in_a_behavior(tm):
    c = tm()
    got = [c.tick(p=p) for p in [0, 5, 7, 1, 0, 5]]
    assert [o["log"] for o in got] == [14, 12354, 1254, 1254, 14, 12354]
    # a second send to a port in one tick replaces the first
    assert [o["twice"] for o in got] == [2, 5, 7, 1, 2, 5]
    assert [o["fr"] for o in got] == [False, True, True, True, False, True]
