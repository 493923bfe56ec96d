"""The plan: every fact the passes proved about one program, which the emitter prints from."""
from __future__ import annotations

from .. import ir
from . import (actuators, arrivals, delayed, direct, functions, groups, hoist, sends, sentflags,
               shared, unroll, widths)


def _inst(bn: str, i) -> str:
    return bn if i is None else f"{bn}[{i}]"


class Plan:
    """What the C of one program may leave out or narrow, pass by pass in the order they run
    (a later pass reads the facts of those before it). optimise=False is the empty plan of the
    plain form: no input read in place or shared, every sent flag tested, no inlining, loops
    kept. The facts that shape the C in both forms (groups, arrivals, delayed outputs read in
    place, counter widths, reachable functions, the schedule's segments) are there in either,
    as the emitter always had them."""

    def __init__(self, prog: ir.Program, optimise: bool = True):
        self.prog = prog
        self.optimise = optimise
        self.behs = {b.name: b for b in prog.behaviors}
        # groups.py (both forms)
        self.groups = groups.groups(prog)
        self.group_of = {x: n for n, names in self.groups.items() for x in names}
        # arrivals.py (both forms)
        self.arrivals_tested = arrivals.tested(prog)
        # sends.py
        self.always = sends.always_sent(prog)
        # delayed.py
        self.direct_delayed = delayed.direct_delayed(prog)
        # widths.py (both forms)
        self.timer_most = widths.timer_bounds(prog)
        self.mtime_most = widths.machine_bounds(prog)
        self.win_most = widths.window_bound(prog)
        self.one_tick = widths.one_tick_windows(prog)
        # functions.py: reachable in both forms, inlined only when optimising
        self.reachable = functions.reachable(prog)
        self.inline = functions.inlined(prog) & self.reachable if optimise else frozenset()
        # unroll.py: the schedule's segments (both forms); instances written one by one
        self.segments = unroll.schedule_segments(prog)
        self.written_out = [unroll.written_out(seg) for seg in self.segments]
        self.unrolled = unroll.unrolled_behaviors(prog) if optimise else frozenset()
        # direct.py
        self.direct_inputs, self.o_init = direct.direct_inputs(self)
        # shared.py
        self.shared_inputs = shared.shared_inputs(self)
        # hoist.py
        self.hoisted = hoist.hoisted(self)
        # sentflags.py
        self.sent_tested = sentflags.tested(self)
        # actuators.py
        self.direct_actuators = actuators.direct_actuators(self)

    # ---- queries over the facts --------------------------------------------------------
    def surely_sent(self, src: ir.Source, delayed: bool, reader) -> bool:
        return sends.surely_sent(self, src, delayed, reader)

    def sent_module(self, src: ir.Source, delayed: bool, reader):
        return sends.sent_module(self, src, delayed, reader)

    def surely_sent_late(self, src: ir.Source) -> bool:
        return sends.surely_sent_late(self, src)

    def copied_delayed(self) -> set:
        return set(self.prog.delayed_outputs) - self.direct_delayed

    def uses_ticked(self) -> bool:
        return any(self.surely_sent_late(ir.Source("out", bn, i, pt))
                   for (bn, i, pt) in self.prog.delayed_outputs)

    # ---- the text dump (blc --emit plan) -----------------------------------------------
    def dump(self) -> str:
        """The plan as text, one fact a line, sorted: a stable thing to diff."""
        p = self.prog
        L = [f"plan {p.name}{'' if self.optimise else ' (plain: no optimisation)'}"]

        def section(title, items):
            L.append(f"{title}:")
            L.extend(f"  {x}" for x in items)
            if not items:
                L.append("  (none)")
        section("instance groups (groups.py)",
                [f"g{n}: {', '.join(names)}" for n, names in sorted(self.groups.items())])
        section("inputs whose arrived flag the rules test (arrivals.py)",
                [f"{bn}.{pt}" for bn in sorted(self.arrivals_tested) for pt in sorted(self.arrivals_tested[bn])])
        section("always sent (sends.py)", [f"{bn}.{pt}" for bn, pt in sorted(self.always)])
        late = sorted((bn, i if i is not None else -1, pt) for (bn, i, pt) in p.delayed_outputs
                      if self.surely_sent_late(ir.Source("out", bn, i, pt)))
        section("delayed, sent every tick but the first: `ticked` (sends.py)",
                [f"{_inst(bn, None if i == -1 else i)}.{pt}" for bn, i, pt in late])
        section("delayed, read before their behavior runs: no copy (delayed.py)",
                [f"{_inst(bn, i)}.{pt}" for bn, i, pt in
                 sorted(self.direct_delayed, key=lambda k: (k[0], -1 if k[1] is None else k[1], k[2]))])
        section("inputs read where their source keeps the message (direct.py)",
                [f"{bn}.{pt} <- " + ", ".join(s.text() + (" delayed" if d else "") for s, d in srcs)
                 for (bn, pt), srcs in self.direct_inputs.items()])
        section("outputs starting at their direct readers' initial value (direct.py)",
                [f"{bn}.{pt} = {v[0]}" + ("" if v[1] is True else f" (elements {sorted(v[1])})")
                 for (bn, pt), v in sorted(self.o_init.items())])
        section("inputs every instance gets alike, delivered to one (shared.py)",
                [f"{bn}.{pt}: {bn}[{k}]" for (bn, pt), k in sorted(self.shared_inputs.items())])
        section("sent flags some code tests, the others unwritten (sentflags.py)",
                [f"{bn}.{pt}" for bn, pt in sorted(self.sent_tested)] if self.optimise else ["(all written)"])
        section("lets the same in every instance, computed by the first (hoist.py)",
                [f"{bn}[{v[0]}].{s.name}" for bn, v in sorted(self.hoisted.items()) for s in v[1]])
        section("actuators written straight to *out (actuators.py)",
                [_inst(n, i) for n, i in sorted(self.direct_actuators, key=lambda k: (k[0], -1 if k[1] is None else k[1]))])
        section("functions reachable (functions.py)", sorted(self.reachable))
        section("functions inlined (functions.py)", sorted(self.inline))
        section("schedule segments (unroll.py)",
                [" ".join("(" + ", ".join(_inst(x.behavior, x.index) for x in blk) + ")" for blk in seg)
                 + (": written out" if out else "") for seg, out in zip(self.segments, self.written_out)])
        section("replicated behaviors with timers and copies written instance by instance (unroll.py)",
                sorted(self.unrolled))
        section("timers, the most ticks a start sets (widths.py)",
                [f"{bn}.{tm}: {'unbounded' if m is None else m}"
                 for (bn, tm), m in sorted(self.timer_most.items())])
        section("machines, the longest `after` (widths.py)",
                [f"{bn}: {'unbounded' if m is None else m}" for bn, m in sorted(self.mtime_most.items())])
        section("windows, the longest a node opens (widths.py)",
                [f"{'unbounded' if self.win_most is None else self.win_most}"] if p.node_count else [])
        return "\n".join(L) + "\n"


def build_plan(prog: ir.Program, optimise: bool = True) -> Plan:
    """Run the passes over prog, in order."""
    return Plan(prog, optimise)
