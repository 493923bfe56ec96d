"""Inputs read where their one wire's source keeps the message: no copy in the instance, no delivery."""
from __future__ import annotations

from .. import ir


def module_resets(prog: ir.Program, name) -> bool:
    return name is not None and any(m.name == name and m.reset for m in prog.modules)


def direct_ok(plan, R: ir.Behavior, src: ir.Source, delayed: bool) -> bool:
    """Whether R's input, whose one wire (no node) comes from src, always holds what src's own
    fields hold whenever R's rules read it: every message src sends reaches it (R runs in that
    tick, or the next for a delayed wire), and src's value changes no other way."""
    if src.kind == "sensor":  # a message every tick, read in the tick it is latched
        return not delayed
    S = plan.behs[src.name]
    if (src.name, src.index, src.port) in plan.prog.out_sinks:  # nodes change the stream
        return False
    always = (S.name, src.port) in plan.always
    if not delayed:
        if R.module is None:  # R sees every message; a reset would change src alone
            return not module_resets(plan.prog, S.module) or always
        # R is switched: src must be frozen with it, or send again as soon as R runs
        return S.module == R.module or (always and S.module is None)
    if R.module is None:
        return not module_resets(plan.prog, S.module)
    # the message of the tick before R's module comes back is not lost if src sent it then
    # too, in every tick
    return always and S.module is None


def grouped(plan, R: ir.Behavior, insts: list, srcs: list) -> bool:
    """Every instance of R reads instance i of a behavior of R's own group (groups.py): the
    source is reached from R's own struct, with no instance number at all."""
    g = plan.group_of
    return R.replicated and R.name in g and all(
        src.kind == "out" and src.index == i and g.get(src.name) == g[R.name]
        for (src, _d), i in zip(srcs, insts))


def read_form(plan, R: ir.Behavior, src: ir.Source, delayed: bool, grp: bool) -> tuple:
    """What R's rules read for src's message, numbers left out: two instances whose forms are
    equal read it with the same C but for numbers (an index, or a table's entry)."""
    if src.kind == "sensor":
        return ("sensor", src.name, src.index is None)
    base = ("out", grp, src.name, src.port, src.index is None, src.elem is None)
    late = delayed and plan.surely_sent_late(src)
    if delayed and (src.name, src.index, src.port) not in plan.direct_delayed:
        return base + ("copied", late)      # last tick's copy, d_ and ds_ (or `ticked`)
    if late:
        return base + ("ticked",)
    m = plan.sent_module(src, delayed, R)
    if m is not None:
        return base + ("module", m)
    return base + (("sure",) if plan.surely_sent(src, delayed, R) else ("flag",))


def direct_inputs(plan) -> tuple[dict, dict]:
    """((behavior, input) -> [(source, delayed) of each instance], (behavior, output) ->
    [initial value, the elements it fixes or True]): the inputs whose rules read the one wire's
    source where it is, because that always equals the latched copy (direct_ok, for every
    instance, each reading it alike), in declaration order; and the sources' initial values,
    made the inputs' (no reader takes the value before a message, so only these see it). An
    input whose initial value disagrees with another reader's of the same source keeps its copy."""
    if not plan.optimise:
        return {}, {}
    from ..check.consteval import zero_value
    p = plan.prog
    direct: dict = {}
    o_init: dict = {}
    for R in p.behaviors:
        insts = list(range(R.count)) if R.replicated else [None]
        for x in R.inputs:
            srcs = []
            for i in insts:
                sk = p.in_sinks[(R.name, i, x.name)]
                if len(sk.inbound) != 1 or sk.nodes or \
                        not direct_ok(plan, R, sk.inbound[0].src, sk.inbound[0].delayed):
                    break
                srcs.append((sk.inbound[0].src, sk.inbound[0].delayed))
            else:
                grp = grouped(plan, R, insts, srcs)
                forms = [read_form(plan, R, src, d, grp) for src, d in srcs]
                if any(f != forms[0] for f in forms[1:]):
                    continue
                # the sources' initial values become the input's
                trial = {k: [list(v[0]) if isinstance(v[0], list) else v[0],
                             v[1] if v[1] is True else set(v[1])]
                         for k, v in o_init.items()}
                ok = True
                for src, _d in srcs:
                    if src.kind != "out":
                        continue
                    key = (src.name, src.port)  # one init function for every instance
                    ot = next(o.ty for o in plan.behs[src.name].outputs if o.name == src.port)
                    cur = trial.setdefault(key, [zero_value(ot), set()])
                    if src.elem is None:
                        if cur[1] and cur[0] != x.init:
                            ok = False
                            break
                        cur[0], cur[1] = x.init, True
                    elif cur[1] is True or src.elem in cur[1]:
                        if cur[0][src.elem] != x.init:
                            ok = False
                            break
                    else:
                        cur[0][src.elem] = x.init
                        cur[1].add(src.elem)
                if not ok:
                    continue
                o_init = trial
                direct[(R.name, x.name)] = srcs
    return direct, o_init
