"""The manifest: a JSON description of a program's C interface, for harnesses to bind by name."""
from __future__ import annotations

import hashlib
import json

from . import __version__, ir
from .types import (ArrayT, BoolT, EnumT, FixedT, FloatT, IntT, StructT, Type, size_align,
                    struct_offsets)


def type_desc(t: Type) -> dict:
    size, align = size_align(t)
    if isinstance(t, IntT):
        return {"kind": "int", "name": t.name, "size": size, "align": align, "signed": t.signed}
    if isinstance(t, BoolT):
        return {"kind": "bool", "size": 1, "align": 1}
    if isinstance(t, FloatT):
        return {"kind": "float", "name": t.name, "size": size, "align": align}
    if isinstance(t, FixedT):
        return {"kind": "fixed", "name": t.name, "storage": t.storage.name,
                "frac_bits": t.fbits, "size": size, "align": align}
    if isinstance(t, EnumT):
        return {"kind": "enum", "name": t.name, "storage": t.storage.name, "size": size,
                "align": align, "values": {m: k for k, m in enumerate(t.members)}}
    if isinstance(t, ArrayT):
        return {"kind": "array", "elem": type_desc(t.elem), "len": t.n, "size": size,
                "align": align}
    if isinstance(t, StructT):
        offs, _s, _a = struct_offsets(t.fields)
        return {"kind": "struct", "name": t.name, "size": size, "align": align,
                "fields": [{"name": n, "offset": o, "type": type_desc(ft)}
                           for (n, ft), o in zip(t.fields, offs)]}
    raise TypeError(t)


def json_value(t: Type, v):
    if isinstance(t, ArrayT):
        return [json_value(t.elem, x) for x in v]
    if isinstance(t, StructT):
        return {n: json_value(ft, v[n]) for n, ft in t.fields}
    if isinstance(t, FixedT):
        return v / (1 << t.fbits)
    if isinstance(t, BoolT):
        return bool(v)
    return v


def _struct(fields: list[dict], types: list[Type]) -> dict:
    if not fields:  # the C struct holds one placeholder byte
        return {"size": 1, "align": 1, "fields": []}
    offs, size, align = struct_offsets([(f["name"], t) for f, t in zip(fields, types)])
    for f, o in zip(fields, offs):
        f["offset"] = o
    return {"size": size, "align": align, "fields": fields}


def manifest(p: ir.Program) -> dict:
    P = p.name
    sens = [{"name": n, "type": type_desc(t)} for n, t, _s in p.sensors]
    acts = []
    for n, t, init, safe, _res, _s in p.actuators:
        acts.append({"name": n, "type": type_desc(t), "default": json_value(t, init),
                     "safe": json_value(t, safe if safe is not None else init)})
    prms = [{"name": n, "type": type_desc(t), "default": json_value(t, v)}
            for n, t, v, _s in p.params]
    out = {
        "manifest_version": 1,
        "blc_version": __version__,
        "program": P,
        "tick_hz": p.hz,
        "tick_work": p.tick_work,
        "c": {"prefix": P, "state": f"{P}_state", "sensors": f"{P}_sensors",
              "actuators": f"{P}_actuators", "params": f"{P}_params", "init": f"{P}_init",
              "tick": f"{P}_tick", "safe": f"{P}_safe", "state_size": f"{P}_state_size",
              "params_of": f"{P}_params_of", "params_default": f"{P}_params_default",
              "tick_hz": f"{P}_tick_hz", "set_trace": f"{P}_set_trace"},
        "sensors": _struct(sens, [t for _n, t, _s in p.sensors]),
        "actuators": _struct(acts, [a[1] for a in p.actuators]),
        "params": _struct(prms, [x[1] for x in p.params]),
    }
    layout = {k: out[k] for k in ("sensors", "actuators", "params")}
    layout = json.loads(json.dumps(layout))
    for sec in layout.values():
        for f in sec["fields"]:
            f.pop("default", None)
            f.pop("safe", None)
    out["layout_hash"] = hashlib.sha256(
        json.dumps(layout, sort_keys=True).encode()).hexdigest()
    out["trace"] = _trace_table(p)
    return out


def _trace_table(p: ir.Program) -> dict:
    from .emit_c import Emitter
    e = Emitter(p, "")
    sinks = []
    for s in e.sink_ids():
        sinks.append({"sink": s.text(), "kind": s.kind, "type": type_desc(s.ty),
                      "from": [x.src.text() for x in s.inbound],
                      "nodes": [{"id": n.id, "kind": n.kind, "by": n.control.text()}
                                for n in s.nodes]})
    ids = e.inst_ids()
    insts = []
    for b in p.behaviors:
        for i in (range(b.count) if b.replicated else [None]):
            insts.append({"id": ids[b.name] + (i or 0),
                          "instance": b.name + ("" if i is None else f"[{i}]"),
                          "states": [s.name for s in b.machine.states] if b.machine else [],
                          "timers": list(b.timers)})
    outs = [f"{b}{'' if i is None else f'[{i}]'}.{port}"
            for (b, i, port), _k in sorted(e.out_ids().items(), key=lambda kv: kv[1])]
    return {"sinks": sinks, "instances": insts, "outputs": outs,
            "modules": [m.name for m in p.modules],
            "modules_active": [m.active for m in p.modules]}
