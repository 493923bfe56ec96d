"""Lets of a replicated behavior that are the same in every instance: computed once a tick."""
from __future__ import annotations

from .. import ir
from .shared import first_instance, schedule_positions


def _same_everywhere(e: ir.Expr, shared: set) -> bool:
    """e's value is the same in every instance's run of one tick: literals, constants,
    parameters (set only between ticks) and inputs every instance gets alike (shared.py), through
    operators and pure functions (BL expressions have no side effects, and every one is total)."""
    if isinstance(e, ir.Lit):
        return True
    if isinstance(e, ir.Ref):
        return e.kind in ("param", "const") or (e.kind == "in" and e.name in shared)
    if isinstance(e, ir.Builtin):
        if e.name == "fresh":
            a = e.args[0]
            return isinstance(a, ir.Ref) and a.kind == "in" and a.name in shared
        return all(_same_everywhere(a, shared) for a in e.args)
    if isinstance(e, ir.Call):
        return all(_same_everywhere(a, shared) for a in e.args)
    if isinstance(e, (ir.Unary, ir.Cast, ir.FieldE)):
        return _same_everywhere(e.a, shared)
    if isinstance(e, ir.Binary):
        return _same_everywhere(e.a, shared) and _same_everywhere(e.b, shared)
    if isinstance(e, ir.Select):
        return all(_same_everywhere(x, shared) for x in (e.c, e.a, e.b))
    if isinstance(e, ir.IndexE):
        return _same_everywhere(e.a, shared) and _same_everywhere(e.i, shared)
    return False


def _costly(e: ir.Expr) -> bool:
    """Worth a state field: a product, a quotient or a call somewhere in it (a read of a
    parameter alone costs what reading the field would)."""
    if isinstance(e, ir.Binary):
        return e.op in ("mul", "div", "mod") or _costly(e.a) or _costly(e.b)
    if isinstance(e, ir.Call):
        return True
    if isinstance(e, (ir.Unary, ir.Cast, ir.FieldE)):
        return _costly(e.a)
    if isinstance(e, ir.Select):
        return any(_costly(x) for x in (e.c, e.a, e.b))
    if isinstance(e, ir.Builtin):
        return any(_costly(a) for a in e.args)
    return False


def hoisted(plan) -> dict:
    """behavior -> (the instance first in the schedule, [the Let statements]): the lets at the top
    level of a replicated behavior's `always` rules whose value is the same in every instance
    (_same_everywhere) and costs a product, a quotient or a call. The first instance computes each
    at the start of its run and keeps it in the state; the others read it (every instance runs in
    the same ticks: they share a module). walk.bl: GroundContact's three load-scaled thresholds,
    18 products a tick where 3 do."""
    out: dict = {}
    if not plan.optimise:
        return out
    by_beh: dict = {}
    for bn, port in plan.shared_inputs:
        by_beh.setdefault(bn, set()).add(port)
    p = plan.prog
    pos = schedule_positions(p)
    for b in p.behaviors:
        if not b.replicated or b.count < 2:
            continue
        first = first_instance(pos, b.name, b.count)
        shared = by_beh.get(b.name, set())
        lets = [s for r in b.rules if r.kind == "always" for s in r.body
                if isinstance(s, ir.Let) and _costly(s.value) and _same_everywhere(s.value, shared)]
        if lets:
            out[b.name] = (first, lets)
    return out
