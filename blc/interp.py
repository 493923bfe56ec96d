"""A reference interpreter of the checked IR, written from docs/language.md (not from the C)."""
from __future__ import annotations

import math
import struct

from . import ir
from .types import ArrayT, BoolT, EnumT, FixedT, FloatT, IntT, StructT

TICKS_MAX = 0xFFFFFFFF


# ---- values (language.md, sections 4 and 5) ------------------------------------------------
def wrap(t: IntT, v: int) -> int:
    v &= (1 << t.bits) - 1
    return v - (1 << t.bits) if t.signed and v >> (t.bits - 1) else v


def f32(x: float) -> float:
    try:
        return struct.unpack("<f", struct.pack("<f", x))[0]
    except OverflowError:
        return math.copysign(math.inf, x)


def int_to_float(v: int, bits: int) -> float:
    """The float nearest the integer v (ties to even), in one rounding."""
    if bits == 64 or abs(v) < 1 << 53:
        return float(v) if bits == 64 else f32(float(v))
    n = abs(v).bit_length() - 24  # keep 24 significant bits, round half to even
    q, r = divmod(abs(v), 1 << n)
    half = 1 << (n - 1)
    if r > half or (r == half and q & 1):
        q += 1
    return f32(math.copysign(float(q << n), v))


def storage(t):
    if isinstance(t, IntT):
        return t
    if isinstance(t, (FixedT, EnumT)):
        return t.storage
    return None


def zero(t):
    if isinstance(t, BoolT):
        return False
    if isinstance(t, FloatT):
        return 0.0
    if isinstance(t, ArrayT):
        return [zero(t.elem) for _ in range(t.n)]
    if isinstance(t, StructT):
        return {n: zero(ft) for n, ft in t.fields}
    return 0


def copy(v):
    if isinstance(v, list):
        return [copy(x) for x in v]
    if isinstance(v, dict):
        return {k: copy(x) for k, x in v.items()}
    return v


def trunc_div(a: int, b: int) -> int:
    q = abs(a) // abs(b)
    return q if (a < 0) == (b < 0) else -q


def float_to_int(x: float, t: IntT) -> int:
    """Truncated toward zero, saturated at t's range; NaN is 0."""
    if math.isnan(x):
        return 0
    if x >= t.hi:
        return t.hi
    if x <= t.lo:
        return t.lo
    return int(x)


def ticks(v: int, unit: str, hz: int) -> int:
    """A duration's tick count (section 8): 0 if negative, ms rounded up, saturating."""
    if v < 0:
        return 0
    t = -(-v * hz // 1000) if unit == "ms" else v * hz if unit == "s" else v
    return min(t, TICKS_MAX)


def convert(v, s, t):
    """`v as t` for v of type s (section 5.4)."""
    if s == t:
        return v
    if isinstance(t, BoolT):
        return v != 0
    if isinstance(s, BoolT):
        v, s = (1 if v else 0), IntT(8, False)
    if isinstance(s, EnumT):
        s = s.storage
    if isinstance(t, FloatT):
        if isinstance(s, FloatT):
            return f32(v) if t.bits == 32 else v
        if isinstance(s, FixedT):
            return int_to_float(v, t.bits) / (1 << s.fbits)
        return int_to_float(v, t.bits)
    if isinstance(t, IntT):
        if isinstance(s, IntT):
            return wrap(t, v)
        if isinstance(s, FixedT):
            return wrap(t, v >> s.fbits)
        return float_to_int(v, t)
    if isinstance(t, FixedT):
        st = t.storage
        if isinstance(s, IntT):
            return wrap(st, v << t.fbits)
        if isinstance(s, FixedT):
            d = t.fbits - s.fbits
            return wrap(st, v << d if d >= 0 else v >> -d)
        return float_to_int(v * float(1 << t.fbits), st)
    if isinstance(t, EnumT):
        return wrap(t.storage, v)
    raise TypeError((s, t))


def arith(op: str, t, a, b):
    if isinstance(t, FloatT):
        if op == "div":
            if b == 0:
                if a == 0 or math.isnan(a):
                    r = math.nan
                else:
                    r = math.copysign(math.inf, a) * math.copysign(1.0, b)
            else:
                r = a / b
        else:
            r = {"add": lambda: a + b, "sub": lambda: a - b, "mul": lambda: a * b}[op]()
        return f32(r) if t.bits == 32 else r
    if isinstance(t, FixedT):
        st = t.storage
        if op == "mul":
            return wrap(st, (a * b) >> t.fbits)
        if op == "div":
            return 0 if b == 0 else wrap(st, trunc_div(a << t.fbits, b))
        t = st
    t = storage(t)
    if op == "add":
        return wrap(t, a + b)
    if op == "sub":
        return wrap(t, a - b)
    if op == "mul":
        return wrap(t, a * b)
    if op == "div":
        return 0 if b == 0 else wrap(t, trunc_div(a, b))
    if op == "mod":
        return a if b == 0 else wrap(t, a - b * trunc_div(a, b))
    if op == "band":
        return wrap(t, a & b)
    if op == "bor":
        return wrap(t, a | b)
    if op == "bxor":
        return wrap(t, a ^ b)
    if op == "shl":
        return 0 if b >= t.bits else wrap(t, a << b)
    if op == "shr":
        return (-1 if a < 0 else 0) if b >= t.bits else a >> b
    raise ValueError(op)


COMPARE = {"eq": lambda a, b: a == b, "ne": lambda a, b: a != b, "lt": lambda a, b: a < b,
           "le": lambda a, b: a <= b, "gt": lambda a, b: a > b, "ge": lambda a, b: a >= b}


class Return(Exception):
    def __init__(self, value):
        self.value = value


# ---- one behavior instance's state ---------------------------------------------------------
class Inst:
    def __init__(self, b: ir.Behavior, index):
        self.b, self.index = b, index
        self.reset()

    def reset(self):
        b = self.b
        self.inputs = {p.name: copy(p.init) for p in b.inputs}
        self.fresh = {p.name: False for p in b.inputs}
        self.vars = {v.name: copy(v.init) for v in b.vars}
        self.timers = {t: 0 for t in b.timers}
        self.expired = {t: False for t in b.timers}
        self.count = 0            # ticks run, for `every` (32 bits)
        self.started = False      # the machine
        self.state = 0
        self.time = 0
        self.sent: dict = {}      # port -> this tick's message, after the output's nodes


class Interpreter:
    """`tick(sensors) -> actuators`, tick by tick as docs/language.md section 14 says."""

    def __init__(self, prog: ir.Program):
        self.p = prog
        self.fns = {f.name: f for f in prog.functions}
        self.behs = {b.name: b for b in prog.behaviors}
        self.mods = {m.name: m for m in prog.modules}
        self.init()

    def init(self):
        p = self.p
        self.params = {n: copy(v) for n, _t, v, _s in p.params}
        self.insts = {}
        for b in p.behaviors:
            for i in (range(b.count) if b.replicated else [None]):
                self.insts[(b.name, i)] = Inst(b, i)
        self.active = {m.name: m.active for m in p.modules}
        self.shared = {m.name: {v.name: copy(v.init) for v in m.vars} for m in p.modules}
        self.shared_prev = copy(self.shared)
        self.windows = {}
        for s in self.all_sinks():
            for n in s.nodes:
                self.windows[n.id] = 0
        self.act = {n: copy(init) for n, _t, init, *_ in p.actuators}
        self.prev_sent: dict = {}   # (behavior, index) -> last tick's messages
        self.prev_sensors = None    # none before tick 1
        self.tick_no = 0

    def all_sinks(self):
        p = self.p
        return list(p.in_sinks.values()) + list(p.out_sinks.values()) + p.act_sinks + p.mod_sinks

    # ---- a tick ------------------------------------------------------------------------
    def tick(self, sensors: dict) -> dict:
        p = self.p
        self.sensors = {n: copy(sensors[n]) for n, _t, _s in p.sensors}   # 1. latch
        self.requests = {m.name: [False, False] for m in p.modules}       # on, off
        for inst_ref in p.schedule:                                        # 2. behaviors
            inst = self.insts[(inst_ref.behavior, inst_ref.index)]
            inst.sent = {}
            if not self.running(inst.b):
                continue
            self.deliver_inputs(inst)
            self.run_rules(inst)
            self.apply_output_nodes(inst)
        for sink in p.act_sinks:                                           # 3. actuators
            got, v = self.arbitrate(sink, None)
            got, v = self.nodes(sink, got, v, None)
            if got:
                if sink.index is None:
                    self.act[sink.name] = copy(v)
                else:
                    self.act[sink.name][sink.index] = copy(v)
        for inst in self.insts.values():                                   # 4. timers
            if not self.running(inst.b):
                continue
            for t in inst.timers:
                inst.expired[t] = False
                if inst.timers[t]:
                    inst.timers[t] -= 1
                    inst.expired[t] = inst.timers[t] == 0
            inst.count = (inst.count + 1) & 0xFFFFFFFF
        wired = []                                                         # M.active wires
        for sink in p.mod_sinks:
            got, v = self.arbitrate(sink, None)
            if got:
                wired.append((sink.name, v))
        self.prev_sent = {k: copy(i.sent) for k, i in self.insts.items()}  # 5. delayed
        self.prev_sensors = self.sensors
        for name, v in wired:                                              # 6. modules
            self.requests[name][0 if v else 1] = True
        for m in p.modules:
            on, off = self.requests[m.name]
            if off and self.active[m.name]:
                self.active[m.name] = False
            elif on and not off and not self.active[m.name]:
                self.active[m.name] = True
                if m.reset:
                    self.reset_module(m)
        self.shared_prev = copy(self.shared)
        self.tick_no += 1
        return copy(self.act)                                              # 7. write

    def running(self, b: ir.Behavior) -> bool:
        return b.module is None or self.active[b.module]

    def reset_module(self, m: ir.Module):
        self.shared[m.name] = {v.name: copy(v.init) for v in m.vars}
        for (bn, _i), inst in self.insts.items():
            if bn in m.behaviors:
                inst.reset()
        for s in list(self.p.in_sinks.values()) + list(self.p.out_sinks.values()):
            if s.name in m.behaviors:
                for n in s.nodes:
                    self.windows[n.id] = 0

    # ---- messages (sections 10, 11, 12) -----------------------------------------------
    def message(self, src: ir.Source, delayed: bool):
        """(sent, value) of a source in this tick (or, delayed, in the last)."""
        if src.kind == "sensor":
            readings = self.prev_sensors if delayed else self.sensors
            if readings is None:
                return False, None
            v = readings[src.name]
            return True, (v if src.index is None else v[src.index])
        sent = (self.prev_sent.get((src.name, src.index), {}) if delayed
                else self.insts[(src.name, src.index)].sent)
        if src.port not in sent:
            return False, None
        v = sent[src.port]
        return True, (v if src.elem is None else v[src.elem])

    def arbitrate(self, sink: ir.Sink, inst):
        msgs, top = [], None
        for x in sink.inbound:      # highest priority first
            if top is not None and x.priority != top:
                break
            got, v = self.message(x.src, x.delayed)
            if got:
                top = x.priority
                msgs.append(v)
        if not msgs:
            return False, None
        if sink.kind == "module":
            return True, all(msgs)  # `false` wins at one priority (section 9)
        mode = sink.resolve
        if len(msgs) == 1 or mode in (None, "first"):
            return True, msgs[0]
        if mode == "last":
            return True, msgs[-1]
        if mode == "max":     # max(max(m1, m2), m3)...: the builtin, in wire order
            r = msgs[0]
            for m in msgs[1:]:
                r = r if r > m else m
            return True, r
        if mode == "min":
            r = msgs[0]
            for m in msgs[1:]:
                r = r if r < m else m
            return True, r
        if mode == "sum":
            r = msgs[0]
            for m in msgs[1:]:
                r = arith("add", sink.ty, r, m)
            return True, r
        if mode == "or":
            return True, any(msgs)
        return True, all(msgs)   # and

    def nodes(self, sink: ir.Sink, got, v, inst):
        for n in sink.nodes:
            c_got, c_v = self.message(n.control, n.delayed)
            if c_got:
                self.windows[n.id] = max(1, self.eval(n.ticks, None))
            if self.windows[n.id] > 0:
                self.windows[n.id] -= 1
                if n.kind == "suppress":
                    got, v = c_got, c_v
                else:
                    got, v = False, None
        return got, v

    def deliver_inputs(self, inst: Inst):
        for port in inst.b.inputs:
            sink = self.p.in_sinks[(inst.b.name, inst.index, port.name)]
            got, v = self.arbitrate(sink, inst)
            got, v = self.nodes(sink, got, v, inst)
            inst.fresh[port.name] = got
            if got:
                inst.inputs[port.name] = copy(v)

    def apply_output_nodes(self, inst: Inst):
        for port in inst.b.outputs:
            sink = self.p.out_sinks.get((inst.b.name, inst.index, port.name))
            if sink is None:
                continue
            got = port.name in inst.sent
            got, v = self.nodes(sink, got, inst.sent.get(port.name), inst)
            if got:
                inst.sent[port.name] = copy(v)
            else:
                inst.sent.pop(port.name, None)

    # ---- rules (section 8) ------------------------------------------------------------
    def run_rules(self, inst: Inst):
        b = inst.b
        for r in b.rules:
            if r.kind == "machine":
                self.run_machine(inst)
            elif r.kind == "always":
                self.block(r.body, inst, {})
            elif r.kind == "whenever":
                if self.eval(r.cond, inst, {}):
                    self.block(r.body, inst, {})
            elif r.kind == "on":
                if inst.fresh[r.port]:
                    env = {r.bind: copy(inst.inputs[r.port])} if r.bind else {}
                    self.block(r.body, inst, env)
            elif r.kind == "expire":
                if inst.expired[r.port]:
                    self.block(r.body, inst, {})
            elif r.kind == "every":
                if inst.count % max(1, self.eval(r.period, inst, {})) == 0:
                    self.block(r.body, inst, {})

    def enter(self, inst: Inst, k: int):
        inst.state, inst.time = k, 0
        self.block(inst.b.machine.states[k].entry, inst, {})

    def run_machine(self, inst: Inst):
        states = inst.b.machine.states
        if not inst.started:
            inst.started = True
            self.enter(inst, 0)
        else:
            inst.time += 1
        st = states[inst.state]
        self.block(st.during, inst, {})
        for t in st.transitions:
            env = {}
            if t.kind == "when":
                fire = self.eval(t.cond, inst, {})
            elif t.kind == "on":
                fire = inst.fresh[t.port]
                if fire and t.bind:
                    env = {t.bind: copy(inst.inputs[t.port])}
            else:
                fire = inst.time >= max(1, self.eval(t.after, inst, {}))
            if fire:
                self.block(t.body, inst, env)
                self.enter(inst, t.target)
                return

    # ---- statements -------------------------------------------------------------------
    def block(self, stmts, inst, env: dict):
        """A rule's, state's or transition's block: env holds its bound message, if any."""
        self.scoped(stmts, inst, env)

    def stmt(self, s, inst, env: dict):
        if isinstance(s, ir.Let):
            env[s.name] = copy(self.eval(s.value, inst, env))
        elif isinstance(s, ir.Assign):
            self.assign(s.target, copy(self.eval(s.value, inst, env)), inst, env)
        elif isinstance(s, ir.If):
            self.scoped(s.then if self.eval(s.cond, inst, env) else s.other, inst, env)
        elif isinstance(s, ir.For):
            for k in range(s.lo, s.hi):
                self.scoped(s.body, inst, env, (s.var, k))
        elif isinstance(s, ir.Return):
            raise Return(None if s.value is None else self.eval(s.value, inst, env))
        elif isinstance(s, ir.Send):
            inst.sent[s.port] = copy(self.eval(s.value, inst, env))
        elif isinstance(s, ir.Start):
            inst.timers[s.timer] = max(1, self.eval(s.ticks, inst, env))
        elif isinstance(s, ir.Stop):
            inst.timers[s.timer] = 0
        elif isinstance(s, ir.Activate):
            self.requests[s.module][0 if s.on else 1] = True
        elif isinstance(s, ir.ExprStmt):
            self.eval(s.expr, inst, env)
        else:
            raise TypeError(s)

    def scoped(self, stmts, inst, env: dict, bind=None):
        """An inner block: its lets (and a loop's variable) shadow env's names inside it and
        vanish after; assignments to env's names stay."""
        shadowed = {}
        if bind is not None:
            shadowed[bind[0]] = env.get(bind[0], _ABSENT)
            env[bind[0]] = bind[1]
        try:
            for s in stmts:
                if isinstance(s, ir.Let) and s.name not in shadowed:
                    shadowed[s.name] = env.get(s.name, _ABSENT)
                self.stmt(s, inst, env)
        finally:
            for k, old in shadowed.items():
                if old is _ABSENT:
                    env.pop(k, None)
                else:
                    env[k] = old

    def assign(self, target, v, inst, env):
        """Writes v at target's place; an index out of range on the way writes nothing."""
        path = []
        e = target
        while isinstance(e, (ir.FieldE, ir.IndexE)):
            if isinstance(e, ir.FieldE):
                path.append(e.name)
            else:
                i = self.eval(e.i, inst, env)
                if not 0 <= i < e.a.ty.n:
                    return
                path.append(i)
            e = e.a
        path.reverse()
        box, key = self.place(e, inst, env)
        if not path:
            box[key] = v
            return
        cur = box[key]
        for k in path[:-1]:
            cur = cur[k]
        cur[path[-1]] = v

    def place(self, ref: ir.Ref, inst, env):
        if ref.kind == "local":
            return env, ref.name
        if ref.kind == "var":
            return inst.vars, ref.name
        if ref.kind == "shared":
            return self.shared[ref.module], ref.name
        raise TypeError(ref.kind)

    # ---- expressions ------------------------------------------------------------------
    def eval(self, e, inst, env=None):
        env = {} if env is None else env
        if isinstance(e, ir.Lit):
            return copy(e.value)
        if isinstance(e, ir.Ref):
            return self.ref(e, inst, env)
        if isinstance(e, ir.Binary):
            if e.op == "land":
                return bool(self.eval(e.a, inst, env)) and bool(self.eval(e.b, inst, env))
            if e.op == "lor":
                return bool(self.eval(e.a, inst, env)) or bool(self.eval(e.b, inst, env))
            a, b = self.eval(e.a, inst, env), self.eval(e.b, inst, env)
            if e.op in COMPARE:
                return COMPARE[e.op](a, b)
            return arith(e.op, e.a.ty, a, b)
        if isinstance(e, ir.Unary):
            a = self.eval(e.a, inst, env)
            if e.op == "not":
                return not a
            if isinstance(e.ty, FloatT):
                return -a
            return wrap(storage(e.ty), -a if e.op == "neg" else ~a)
        if isinstance(e, ir.Select):
            return self.eval(e.a if self.eval(e.c, inst, env) else e.b, inst, env)
        if isinstance(e, ir.Cast):
            return convert(self.eval(e.a, inst, env), e.a.ty, e.ty)
        if isinstance(e, ir.FieldE):
            return self.eval(e.a, inst, env)[e.name]
        if isinstance(e, ir.IndexE):
            arr, i = self.eval(e.a, inst, env), self.eval(e.i, inst, env)
            return arr[i] if 0 <= i < len(arr) else zero(e.ty)
        if isinstance(e, ir.Call):
            f = self.fns[e.fn]
            local = {n: copy(self.eval(a, inst, env)) for (n, _t), a in zip(f.params, e.args)}
            try:
                self.scoped(f.body, None, local)
            except Return as r:
                return r.value
            return None
        if isinstance(e, ir.Builtin):
            return self.builtin(e, inst, env)
        if isinstance(e, ir.ArrayE):
            return [copy(self.eval(x, inst, env)) for x in e.elems]
        if isinstance(e, ir.StructE):
            return {n: copy(self.eval(x, inst, env)) for n, x in e.fields}
        if isinstance(e, ir.Ticks):
            return ticks(self.eval(e.value, inst, env), e.unit, e.hz)
        raise TypeError(e)

    def ref(self, e: ir.Ref, inst, env):
        k = e.kind
        if k == "local":
            return env[e.name]
        if k == "param":
            return self.params[e.name]
        if k == "const":
            return e.value
        if k == "var":
            return inst.vars[e.name]
        if k == "in":
            return inst.inputs[e.name]
        if k == "shared":
            return (self.shared if e.access == "cur" else self.shared_prev)[e.module][e.name]
        if k == "index":
            return wrap(e.ty, inst.index)
        if k == "timer":
            return inst.timers[e.name] != 0
        raise TypeError(k)

    def builtin(self, e: ir.Builtin, inst, env):
        if e.name == "fresh":
            return inst.fresh[e.args[0].name]
        args = [self.eval(a, inst, env) for a in e.args]
        t = e.ty
        if e.name == "min":
            return args[0] if args[0] < args[1] else args[1]
        if e.name == "max":
            return args[0] if args[0] > args[1] else args[1]
        if e.name == "clamp":
            x, lo, hi = args
            return lo if x < lo else hi if x > hi else x
        if e.name == "abs":
            a = args[0]
            return (-a if a < 0 else a) if isinstance(t, FloatT) else wrap(storage(t), abs(a))
        st = storage(t)
        r = args[0] + args[1] if e.name == "sat_add" else args[0] - args[1]
        return max(st.lo, min(st.hi, r))


_ABSENT = object()


# ---- `blc run P.bl --sensors FILE.csv` ------------------------------------------------------
def scalar_columns(name: str, t):
    """(column name, path) for every scalar inside a value of type t: `force[3]`, `pose.alpha`."""
    if isinstance(t, ArrayT):
        out = []
        for k in range(t.n):
            out += [(c, (k,) + p) for c, p in scalar_columns(f"{name}[{k}]", t.elem)]
        return out
    if isinstance(t, StructT):
        out = []
        for n, ft in t.fields:
            out += [(c, (n,) + p) for c, p in scalar_columns(f"{name}.{n}", ft)]
        return out
    return [(name, ())]


def leaf_type(t, path):
    for k in path:
        t = t.elem if isinstance(t, ArrayT) else t.field(k)
    return t


def parse_scalar(text: str, t):
    """A CSV cell: integers, `true`/`false` (or 0/1), floats, fixed point as its real value
    (rounded to the nearest step, like a literal), an enum by member name or number."""
    text = text.strip()
    if isinstance(t, BoolT):
        if text.lower() in ("true", "1"):
            return True
        if text.lower() in ("false", "0"):
            return False
        raise ValueError(f"`{text}` is not a bool")
    if isinstance(t, FloatT):
        return f32(float(text)) if t.bits == 32 else float(text)
    if isinstance(t, FixedT):
        raw = round(float(text) * (1 << t.fbits))
        return max(t.storage.lo, min(t.storage.hi, raw))
    if isinstance(t, EnumT):
        if text in t.members:
            return t.members.index(text)
        return wrap(t.storage, int(text, 0))
    v = int(text, 0)
    if not t.lo <= v <= t.hi:
        raise ValueError(f"{v} does not fit in `{t}`")
    return v


def format_scalar(v, t) -> str:
    if isinstance(t, BoolT):
        return "true" if v else "false"
    if isinstance(t, FixedT):
        return repr(v / (1 << t.fbits))
    if isinstance(t, EnumT):
        return t.members[v] if 0 <= v < len(t.members) else str(v)
    return repr(v) if isinstance(v, float) else str(v)


def get_path(v, path):
    for k in path:
        v = v[k]
    return v


def set_path(box, name, path, v):
    if not path:
        box[name] = v
        return
    cur = box[name]
    for k in path[:-1]:
        cur = cur[k]
    cur[path[-1]] = v


def main(argv=None) -> int:
    import argparse
    import csv
    import sys

    from .driver import compile_ir
    ap = argparse.ArgumentParser(prog="blc run", description="Run a program in blc's reference "
                                 "interpreter: a CSV of sensors in, a CSV of actuators out.")
    ap.add_argument("input", help="the root .bl file")
    ap.add_argument("--sensors", metavar="FILE.csv",
                    help="one row per tick (docs/language.md, section 17); without it, --ticks "
                         "ticks with every sensor at zero")
    ap.add_argument("--ticks", type=int, default=None, help="how many ticks (default: the rows)")
    ap.add_argument("-I", dest="include", action="append", default=[], metavar="DIR")
    ap.add_argument("-o", "--output", help="the CSV to write (default: standard output)")
    args = ap.parse_args(argv)
    prog, rep = compile_ir(args.input, args.include)
    if rep.diags:
        print(rep.render(), file=sys.stderr)
    if prog is None:
        return 1
    sens_cols = {}
    for n, t, _s in prog.sensors:
        for c, path in scalar_columns(n, t):
            sens_cols[c] = (n, path, leaf_type(t, path))
    prm_cols = {}
    for n, t, _v, _s in prog.params:
        for c, path in scalar_columns(n, t):
            prm_cols["param." + c] = (n, path, leaf_type(t, path))
    rows = []
    if args.sensors:
        try:
            with open(args.sensors, newline="", encoding="utf-8") as f:
                reader = csv.DictReader(f)
                header = reader.fieldnames or []
                for c in header:
                    if c.strip() != "tick" and c.strip() not in sens_cols \
                            and c.strip() not in prm_cols:
                        print(f"blc run: error: {args.sensors}: column `{c}` names no sensor "
                              "or parameter", file=sys.stderr)
                        return 1
                rows = list(reader)
        except OSError as e:
            print(f"blc run: error: cannot read `{args.sensors}`: {e.strerror}", file=sys.stderr)
            return 1
    n_ticks = args.ticks if args.ticks is not None else len(rows)
    it = Interpreter(prog)
    sensors = {n: zero(t) for n, t, _s in prog.sensors}
    act_cols = []
    for n, t, *_ in prog.actuators:
        act_cols += [(c, n, path, leaf_type(t, path)) for c, path in scalar_columns(n, t)]
    out = open(args.output, "w", newline="", encoding="utf-8") if args.output else sys.stdout
    try:
        w = csv.writer(out, lineterminator="\n")
        w.writerow(["tick"] + [c for c, *_ in act_cols])
        for k in range(n_ticks):
            row = rows[k] if k < len(rows) else {}
            for c, cell in row.items():
                c = c.strip()
                if c == "tick" or cell is None or cell.strip() == "":
                    continue  # an empty cell keeps the last value
                try:
                    if c in sens_cols:
                        name, path, t = sens_cols[c]
                        set_path(sensors, name, path, parse_scalar(cell, t))
                    else:
                        name, path, t = prm_cols[c]
                        set_path(it.params, name, path, parse_scalar(cell, t))
                except ValueError as e:
                    print(f"blc run: error: {args.sensors}: row {k + 2}, column `{c}`: {e}",
                          file=sys.stderr)
                    return 1
            acts = it.tick(sensors)
            w.writerow([k] + [format_scalar(get_path(acts[n], path), t)
                              for _c, n, path, t in act_cols])
    finally:
        if out is not sys.stdout:
            out.close()
    return 0
