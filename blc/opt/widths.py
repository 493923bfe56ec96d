"""Counter widths: the most ticks each timer and each machine's time in state must count."""
from __future__ import annotations

from .. import ir
from ..types import IntT


def duration_bound(e) -> int | None:
    """The most ticks a duration can be: a constant, or a parameter (or input) of 16 bits or
    fewer in ticks, ms or s; None when it is not known."""
    if isinstance(e, ir.Lit) and isinstance(e.value, int):
        return max(e.value, 0)
    if isinstance(e, ir.Ticks):
        v, t = e.value, e.value.ty
        if isinstance(v, ir.Lit) and isinstance(v.value, int):
            most = max(v.value, 0)
        elif isinstance(t, IntT) and t.bits <= 16:
            most = t.hi
        else:
            return None
        if e.unit == "ms":
            return -(-most * e.hz // 1000)
        if e.unit == "s":
            return most * e.hz
        return most
    return None


def timer_bounds(prog: ir.Program) -> dict:
    """(behavior, timer) -> the most ticks left a start of it can set, or None when some start
    has no bound (`start t for 25 ticks` has one): an 8-bit CPU counts it down every tick, so a
    narrow counter saves time as well as RAM."""
    out = {}
    for b in prog.behaviors:
        for timer in b.timers:
            most = 1
            for x in ir.walk(*b.rules, *([b.machine] if b.machine else [])):
                if isinstance(x, ir.Start) and x.timer == timer:
                    d = duration_bound(x.ticks)
                    if d is None:
                        most = None
                        break
                    most = max(most, d)
            out[(b.name, timer)] = most
    return out


def machine_bounds(prog: ir.Program) -> dict:
    """behavior -> the longest `after` of its machine, or None when one has no bound: the
    ticks in a state are only compared with these, so a counter that saturates at the longest
    (or beyond) gives the same answers."""
    out = {}
    for b in prog.behaviors:
        if not b.machine:
            continue
        most = 1
        for st in b.machine.states:
            for t in st.transitions:
                if t.kind == "after":
                    d = duration_bound(t.after)
                    if d is None:
                        most = None
                        break
                    most = max(most, d)
            if most is None:
                break
        out[b.name] = most
    return out


def window_bound(prog: ir.Program) -> int | None:
    """The longest window of any suppression or inhibition node (its ticks, at least 1), or None
    when one has no bound: the one array of window counters, decremented for every node in every
    tick its target is evaluated, then takes the narrowest type that holds it (walk: 38 windows
    of 1 tick in 8 bits instead of 32)."""
    most = 1
    sinks = list(prog.in_sinks.values()) + list(prog.out_sinks.values()) + list(prog.act_sinks) + \
        list(prog.mod_sinks)
    for sink in sinks:
        for n in sink.nodes:
            d = duration_bound(n.ticks)
            if d is None:
                return None
            most = max(most, d)
    return most


def one_tick_windows(prog: ir.Program) -> frozenset:
    """The ids of the nodes whose window is always one tick (a duration of at most 1: `for 1
    ticks`, `for 10 ms` at 100 Hz). Such a window opens in the tick its controller sends and
    closes at the end of that same tick (its counter is set, then counted down, in the one place
    its target is evaluated), so it is open exactly when the controller sent this tick: the
    emitter tests that and keeps no counter (walk: 38 nodes of 38)."""
    out = set()
    sinks = list(prog.in_sinks.values()) + list(prog.out_sinks.values()) + list(prog.act_sinks) + \
        list(prog.mod_sinks)
    for sink in sinks:
        for n in sink.nodes:
            d = duration_bound(n.ticks)
            if d is not None and d <= 1:
                out.add(n.id)
    return frozenset(out)
