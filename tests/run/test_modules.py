"""Section 9: activation requests, freezing, lost messages, frozen windows, reset modules."""
import pytest


def mb_outputs(r):
    """Mb's outputs in its r-th running tick (from 0): a function of r only, since it freezes."""
    return dict(n=r + 1, tm=r < 5, ev=r // 3 + 1, ex=1 if r >= 5 else 0, st=(r // 4) % 2)


def check_m(c, cmds, active, n_ticks):
    """cmds: tick -> cmd; active: the ticks in which M runs, worked out by hand."""
    r = -1
    last = None
    for t in range(n_ticks):
        out = c.tick(cmd=cmds.get(t, 0))
        if t in active:
            r += 1
            last = mb_outputs(r)
        assert {k: out[k] for k in last} == last, t
        assert out["sh"] == (last["n"] if t in active else 999), t


@pytest.fixture(scope="module")
def mod(build):
    return lambda: build("modules")


def test_statements_take_effect_next_tick_and_deactivate_wins(mod):
    cmds = {5: 2, 7: 1 | 2, 9: 1, 12: 4, 13: 8, 15: 4 | 2, 16: 1 | 8, 17: 4}
    active = set(range(0, 6)) | set(range(10, 14)) | set(range(18, 30))
    check_m(mod(), cmds, active, 30)


def test_timer_every_and_machine_freeze(mod):
    # off during ticks 3..5: the timer started at tick 0 for 5 ticks is still running at 6, 7
    cmds = {2: 2, 5: 1, 12: 8, 20: 4}
    active = {0, 1, 2} | set(range(6, 13)) | set(range(21, 40))
    check_m(mod(), cmds, active, 40)
    c = mod()
    tms = [c.tick(cmd=cmds.get(t, 0))["tm"] for t in range(10)]
    assert tms == [True, True, True, True, True, True, True, True, False, False]


def test_wire_activation_both_values_one_tick(mod):
    # the second send of the tick replaces the first: 4|8 sends false
    check_m(mod(), {3: 4 | 8, 6: 4}, set(range(0, 4)) | set(range(7, 12)), 12)


def test_messages_to_a_frozen_module_are_lost(mod):
    c = mod()
    plan = [(0, 0), (11, 0), (0, 2), (22, 0), (0, 1), (0, 0), (33, 0)]
    out = [c.tick(s=s, cmd=cmd) for s, cmd in plan]
    assert [o["xo"] for o in out] == [-1, 11, 11, 11, 11, 11, 33]
    assert [o["xf"] for o in out] == [False, True, False, False, False, False, True]


def test_windows_on_a_frozen_module_stop_counting(mod):
    c = mod()
    plan = [(0, 0), (1, 64), (2, 2), (3, 0), (4, 1), (5, 0), (6, 0), (7, 0)]
    out = [c.tick(z=z, cmd=cmd)["zo"] for z, cmd in plan]
    # window of 3 opened at tick 1: ticks 1, 2 and, after the pause (3, 4), tick 5
    assert out == [0, 5000, 5000, 5000, 5000, 5000, 6, 7]


def test_reset_module_starts_again(mod):
    c = mod()
    cmds = {2: 16, 6: 32, 8: 16, 10: 32, 12: 128}
    out = [c.tick(cmd=cmds.get(t, 0)) for t in range(17)]
    got = [(o["rn"], o["rtm"], o["rst"], o["rv"]) for o in out]
    # runs, timer (3 ticks from its first run), machine (A for 2 ticks, then B), module var 7+runs
    first = [(1, True, 1, 8), (2, True, 1, 9), (3, True, 2, 10), (4, False, 2, 11)]
    assert got[0:3] == [(0, False, 0, 0)] * 3                   # inactive at start
    assert got[3:7] == first
    assert got[7:9] == [first[3]] * 2                           # frozen: actuators hold
    assert got[9:11] == first[0:2]                              # reset on reactivation
    assert got[11:13] == [first[1]] * 2
    assert got[13:17] == first                                  # by wire, reset again


def test_module_sent_flag_follows_the_module(build):
    # module_sent.bl: S (in M) sends o, p, q every tick it runs; R's fresh(o) in the same tick is
    # M's being active (the C reads mod_active for the flag), fresh(p) over the delayed wire the
    # tick before's; the interpreter follows every tick
    from .conftest import PROGRAMS, WithInterpreter
    c = WithInterpreter(build("module_sent"), str(PROGRAMS / "module_sent.bl"))
    cmds = {3: 1, 4: 2, 7: 1, 12: 2, 13: 1, 14: 2}
    on = True
    seen = []
    for t in range(20):
        out = c.tick(c=cmds.get(t, 0), x=t + 10)
        seen.append((out["a"], out["d"], out["b"]))
        assert out["a"] == (t + 10 if on else -1), t
        if cmds.get(t) == 1:
            on = False
        elif cmds.get(t) == 2:
            on = True
    assert {a for a, _d, _b in seen} >= {-1, 10}
