"""blc/opt/widths.py: the most ticks each timer and each machine's time in state count."""
from blc.opt import build_plan

PROGRAM = """
program wid at 100 hz;
sensor go: bool;
param brief: u8 = 3;
param lengthy: u32 = 100000;
behavior T {
    in go: bool;
    timer small;
    timer ms;
    timer by_param;
    timer unbounded;
    timer idle;
    always {
        if go {
            start small for 25 ticks;
            start small for 200 ticks;
            start ms for 3000 ms;
            start by_param for brief ticks;
            start unbounded for lengthy ticks;
        }
    }
}
behavior M {
    in go: bool;
    machine {
        state A {
            when go -> B;
            after 2 s -> B;
        }
        state B {
            after 300 ticks -> A;
        }
    }
}
behavior N {
    machine {
        state A {
            after lengthy ticks -> A;
        }
    }
}
wire go -> T.go, M.go;
"""


def test_timer_and_machine_bounds(compiled):
    plan = build_plan(compiled(PROGRAM))
    assert plan.timer_most == {
        ("T", "small"): 200,        # the longest of its starts
        ("T", "ms"): 300,           # 3000 ms at 100 Hz
        ("T", "by_param"): 255,     # a u8 parameter
        ("T", "unbounded"): None,   # a u32: the counter stays 32 bits
        ("T", "idle"): 1,           # never started
    }
    assert plan.mtime_most == {"M": 300, "N": None}   # after 2 s = 200 ticks, after 300 ticks


WINDOWS = """
program win at 100 hz;
sensor go: bool;
param wide: u16 = 400;
param huge: u32 = 100000;
behavior S { in go: bool; out o: i16; always { if go { send o(1); } } }
behavior R { in a: i16; in b: i16; out x: i16; always { send x(a + b); } }
wire go -> S.go;
wire S.o -> R.a, R.b;
suppress R.a with S.o for 3 ticks;
inhibit R.b by S.o for %s;
"""


def test_window_bound(compiled):
    """The window counters take the longest window: in ticks, ms, or a parameter's range; one
    without a bound keeps 32 bits."""
    assert build_plan(compiled(WINDOWS % "2 ticks")).win_most == 3
    assert build_plan(compiled(WINDOWS % "300 ms")).win_most == 30
    assert build_plan(compiled(WINDOWS % "wide ticks")).win_most == 65535
    assert build_plan(compiled(WINDOWS % "huge ticks")).win_most is None


def test_one_tick_windows(compiled):
    """A window of at most one tick keeps no counter: open exactly in the tick its controller
    sends (`for 1 ticks`, `for 10 ms` at 100 Hz, a zero); a longer one, or a parameter's, keeps it."""
    from blc.opt.widths import one_tick_windows

    def nodes(d):
        prog = compiled(WINDOWS % d)
        ids = {n.kind: n.id for s in list(prog.in_sinks.values()) for n in s.nodes}
        return ids, one_tick_windows(prog)
    for d in ("1 ticks", "10 ms", "0 ticks"):
        ids, one = nodes(d)
        assert ids["inhibit"] in one and ids["suppress"] not in one     # the suppressor's is 3 ticks
    for d in ("2 ticks", "wide ticks", "11 ms"):
        ids, one = nodes(d)
        assert ids["inhibit"] not in one
