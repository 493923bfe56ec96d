"""Outputs sent in every tick their behavior runs, and the sources whose sent flag need not be tested."""
from __future__ import annotations

from .. import ir


def always_sent(prog: ir.Program) -> frozenset:
    """(behavior, output) that the behavior sends in every tick it runs: an `always` rule, or the
    `during` of every state of its machine, sends it whatever the conditions inside (a send in
    both branches of an if, or in a loop that runs at least once, counts)."""
    out = set()
    for b in prog.behaviors:
        for o in b.outputs:
            port = o.name

            def sends(ss) -> bool:
                for x in ss:
                    if isinstance(x, ir.Send) and x.port == port:
                        return True
                    if isinstance(x, ir.If) and sends(x.then) and sends(x.other):
                        return True
                    if isinstance(x, ir.For) and x.lo < x.hi and sends(x.body):
                        return True
                return False
            if any((r.kind == "always" and sends(r.body)) or
                   (r.kind == "machine" and all(sends(st.during) for st in b.machine.states))
                   for r in b.rules):
                out.add((b.name, port))
    return frozenset(out)


def surely_sent(plan, src: ir.Source, delayed: bool, reader) -> bool:
    """src carries a message in every tick in which reader (a behavior; None: steps 3 and 6,
    every tick) takes it: a same-tick output with no node that its behavior sends whenever it
    runs, and a behavior that runs whenever the reader does (no module, or the reader's). Its
    sent flag need not be tested."""
    if not plan.optimise or src.kind != "out" or delayed or reader is False:
        return False
    S = plan.behs[src.name]
    if (src.name, src.index, src.port) in plan.prog.out_sinks:
        return False
    if S.module is not None and (reader is None or S.module != reader.module):
        return False
    return (src.name, src.port) in plan.always


def surely_sent_late(plan, src: ir.Source) -> bool:
    """A delayed wire from src carries a message in every tick but the first: an output with no
    node that its behavior, in no module (so it runs every tick), sends whenever it runs. Its
    sent flag is the state's `ticked` (0 until the end of tick 0)."""
    if not plan.optimise or src.kind != "out" or (src.name, src.index, src.port) in plan.prog.out_sinks:
        return False
    return plan.behs[src.name].module is None and (src.name, src.port) in plan.always


def sent_module(plan, src: ir.Source, delayed: bool, reader):
    """The module whose being active is src's sent flag where reader (a behavior; None: steps 3
    and 4) takes it in the same tick: a same-tick output with no node that its behavior, in a
    module, sends whenever it runs, read by a reader that surely_sent does not cover. The
    behavior runs in a tick exactly while its module is active, and that changes only at the
    end of a tick (step 6), so the flag is `mod_active` of the module and is neither set nor
    cleared; None otherwise."""
    if not plan.optimise or src.kind != "out" or delayed or reader is False:
        return None
    S = plan.behs[src.name]
    if S.module is None or (src.name, src.index, src.port) in plan.prog.out_sinks:
        return None
    if (src.name, src.port) not in plan.always or surely_sent(plan, src, delayed, reader):
        return None
    return S.module
