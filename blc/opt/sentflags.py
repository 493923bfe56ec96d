"""Sent flags some code tests: the others are neither cleared nor set."""
from __future__ import annotations

from .. import ir


def flag_read(plan, src: ir.Source, delayed: bool, reader) -> bool:
    """Whether reading src's message where reader runs (a behavior; None: steps 3 and 6) tests
    its sent flag s_: not for a sensor, a copied delayed output (its ds_ copy is tested, and the
    copy reads s_: see tested), one surely sent, one whose `ticked` stands for the flag, or one
    whose module's `mod_active` does (sends.sent_module)."""
    if src.kind != "out":
        return False
    late = delayed and plan.surely_sent_late(src)
    if delayed and (src.name, src.index, src.port) not in plan.direct_delayed:
        return False
    return not plan.surely_sent(src, delayed, reader) and not late \
        and plan.sent_module(src, delayed, reader) is None


def tested(plan) -> frozenset:
    """(behavior, output) whose sent flag some code tests: a read of it on a wire or as a node's
    control (flag_read) wherever the message is taken, an output with nodes (its own message is
    the stream they act on), and a delayed output copied at the end of the tick, unless
    `ticked` stands for its copy's flag. An output whose every reader takes its message as
    surely sent (sends.py) needs no flag."""
    p = plan.prog
    out = set()

    def reads(sink, reader, nodes=True):
        for x in sink.inbound:
            if flag_read(plan, x.src, x.delayed, reader):
                out.add((x.src.name, x.src.port))
        for n in (sink.nodes if nodes else ()):
            if flag_read(plan, n.control, n.delayed, reader):
                out.add((n.control.name, n.control.port))
    for inst in p.schedule:
        b = plan.behs[inst.behavior]
        for x in b.inputs:
            reads(p.in_sinks[(b.name, inst.index, x.name)], b)
        for x in b.outputs:
            sink = p.out_sinks.get((b.name, inst.index, x.name))
            if sink is not None:
                out.add((b.name, x.name))
                reads(sink, b)
    for sink in p.act_sinks:
        reads(sink, None)
    for sink in p.mod_sinks:
        reads(sink, None, nodes=False)
    for (bn, i, port) in plan.copied_delayed():
        if not plan.surely_sent_late(ir.Source("out", bn, i, port)):
            out.add((bn, port))
    return frozenset(out)
