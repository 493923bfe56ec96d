"""Lowering: the checked pieces become one ir.Program, with every sink and type laid out."""
from __future__ import annotations

from . import ir
from .types import ArrayT, EnumT, StructT


def build_program(d, params, sensors, actuators, functions, behaviors, modules, net, source):
    # every input port of every instance has a sink, wired or not, so the C is uniform
    for b in behaviors:
        for i in (range(b.count) if b.replicated else [None]):
            for p in b.inputs:
                key = (b.name, i, p.name)
                if key not in net.in_sinks:
                    net.in_sinks[key] = ir.Sink("in", b.name, i, p.name, p.ty, p.resolve)
    act_sinks = [net.act_sinks[k] for k in sorted(net.act_sinks, key=_act_key)]
    mod_sinks = [net.mod_sinks[k] for k in sorted(net.mod_sinks)]
    consts = []
    for name in d.consts:
        t, v = d._consts.get(name, (None, None))
        if t is not None and isinstance(t, (ArrayT, StructT)):
            consts.append((name, t, v))
    prog = ir.Program(
        name=d.name, source=source, hz=d.hz, types=[], consts=consts, params=params,
        sensors=sensors, actuators=actuators, functions=functions, behaviors=behaviors,
        modules=modules, schedule=net.schedule, in_sinks=net.in_sinks,
        out_sinks=net.out_sinks, act_sinks=act_sinks, mod_sinks=mod_sinks,
        delayed_outputs=net.delayed_outputs, node_count=net.node_count,
        delayed_sensors=net.delayed_sensors)
    prog.types = _types_in_order(prog)
    return prog


def _act_key(k):
    return (k[0], -1 if k[1] is None else k[1])


def _types_in_order(prog: ir.Program) -> list:
    """All struct, enum and array types the program uses, each after the types it contains."""
    seen: dict = {}

    def add(t):
        if t is None or t in seen:
            return
        if isinstance(t, ArrayT):
            add(t.elem)
        elif isinstance(t, StructT):
            for _n, ft in t.fields:
                add(ft)
        elif not isinstance(t, EnumT):
            return
        seen[t] = None

    def walk(*roots):
        for x in ir.walk(*roots):
            if isinstance(x, ir.Expr):
                add(x.ty)
            elif isinstance(x, (ir.Let, ir.For)):
                add(x.ty)

    for _n, t, *_ in prog.params + prog.sensors + prog.actuators:
        add(t)
    for _n, t, _v in prog.consts:
        add(t)
    for f in prog.functions:
        for _n, t in f.params:
            add(t)
        add(f.ret)
        walk(*f.body)
    for b in prog.behaviors:
        for p in b.inputs + b.outputs:
            add(p.ty)
        for v in b.vars:
            add(v.ty)
        walk(*b.rules)
        if b.machine:
            walk(b.machine)
    for m in prog.modules:
        for v in m.vars:
            add(v.ty)
    for s in list(prog.in_sinks.values()) + list(prog.out_sinks.values()) + prog.act_sinks:
        for n in s.nodes:
            walk(n.ticks)
    return list(seen)
