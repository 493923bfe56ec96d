"""Inputs every instance of a replicated behavior gets alike: delivered once, to the first."""
from __future__ import annotations


def schedule_positions(prog) -> dict:
    """(behavior, instance index) -> the position of its first step in the schedule."""
    pos: dict = {}
    for k, x in enumerate(prog.schedule):
        pos.setdefault((x.behavior, x.index), k)
    return pos


def first_instance(pos: dict, name: str, count: int) -> int:
    """The instance of a replicated behavior that runs first in a tick (pos: schedule_positions;
    an instance not scheduled counts as last)."""
    return min(range(count), key=lambda i: pos.get((name, i), 1 << 30))


def shared_inputs(plan) -> dict:
    """(behavior, input) -> the instance whose copy of the input every instance reads: the
    input of a replicated behavior whose instances all have the same wires (the same sources,
    priorities and delays; no node, no source among them) and no source that runs between its
    first and last instance in the schedule. Every instance then gets the same messages, in the
    same ticks (they share a module, and its reset resets them alike), so the first one's
    delivery is every one's: the others only repeat its trace events. (Inputs read in place,
    direct.py, are not among them.)"""
    out: dict = {}
    if not plan.optimise:
        return out
    p = plan.prog
    direct = plan.direct_inputs
    pos = schedule_positions(p)
    for R in p.behaviors:
        if not R.replicated or R.count < 2:
            continue
        at = [pos[(R.name, i)] for i in range(R.count) if (R.name, i) in pos]
        if len(at) != R.count:
            continue
        lo, hi = min(at), max(at)
        first = first_instance(pos, R.name, R.count)
        for x in R.inputs:
            if (R.name, x.name) in direct:
                continue
            sinks = [p.in_sinks[(R.name, i, x.name)] for i in range(R.count)]

            def wires(sk):
                return [(w.src.kind, w.src.name, w.src.index, w.src.port, w.src.elem, w.priority,
                         w.delayed) for w in sk.inbound], sk.resolve
            if any(sk.nodes for sk in sinks) or not sinks[0].inbound or \
                    any(wires(sk) != wires(sinks[0]) for sk in sinks[1:]):
                continue
            ok = True
            for w in sinks[0].inbound:
                if w.src.kind != "out":
                    continue
                if w.src.name == R.name:
                    ok = False
                    break
                src_at = [k for (bn, i), k in pos.items() if bn == w.src.name and
                          (w.src.index is None or i == w.src.index)]
                if any(lo < k < hi for k in src_at):
                    ok = False
                    break
            if ok:
                out[(R.name, x.name)] = first
    return out
