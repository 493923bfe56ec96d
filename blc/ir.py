"""The IR: a checked, typed, resolved program, and its stable text dump (the golden contract)."""
from __future__ import annotations

from dataclasses import dataclass, field

from .source import Span
from .types import Type


# ---- expressions (every one carries its type) ----------------------------------------------
@dataclass(eq=False)
class Expr:
    ty: Type


@dataclass(eq=False)
class Lit(Expr):
    value: object  # int (storage value for fixed/enum), float, bool, list (array), dict (struct)


@dataclass(eq=False)
class Ref(Expr):
    kind: str   # local | param | var | shared | in | const | index | timer | loop
    name: str
    module: str | None = None   # shared: owning module
    access: str = "prev"        # shared: cur | prev (decided after all writers are known)
    value: object = None        # const: the constant's value


@dataclass(eq=False)
class Unary(Expr):
    op: str  # neg | not | bnot
    a: Expr


@dataclass(eq=False)
class Binary(Expr):
    op: str  # add sub mul div mod shl shr band bor bxor eq ne lt le gt ge land lor
    a: Expr
    b: Expr
    always: bool | None = None  # a comparison the checker found constant (BL0904)


@dataclass(eq=False)
class Select(Expr):
    c: Expr
    a: Expr
    b: Expr


@dataclass(eq=False)
class Cast(Expr):
    a: Expr
    always: bool | None = None  # a conversion to bool the checker found constant (BL0904)


@dataclass(eq=False)
class FieldE(Expr):
    a: Expr
    name: str


@dataclass(eq=False)
class IndexE(Expr):
    a: Expr
    i: Expr


@dataclass(eq=False)
class Call(Expr):
    fn: str
    args: list


@dataclass(eq=False)
class Builtin(Expr):
    name: str  # min max abs clamp sat_add sat_sub fresh
    args: list


@dataclass(eq=False)
class ArrayE(Expr):
    elems: list


@dataclass(eq=False)
class StructE(Expr):
    fields: list  # [(name, Expr)] in declaration order


@dataclass(eq=False)
class Ticks(Expr):
    """A duration converted to ticks (u32, never below 0): value in ticks, ms or s."""
    value: Expr
    unit: str  # ticks | ms | s
    hz: int


# ---- statements -------------------------------------------------------------------------
@dataclass(eq=False)
class Let:
    name: str
    ty: Type
    value: Expr
    read: bool = True   # False: no code reads the local (BL0903)


@dataclass(eq=False)
class Assign:
    target: Expr
    value: Expr


@dataclass(eq=False)
class If:
    cond: Expr
    then: list
    other: list


@dataclass(eq=False)
class For:
    var: str
    ty: Type
    lo: int
    hi: int
    body: list


@dataclass(eq=False)
class Return:
    value: Expr | None


@dataclass(eq=False)
class Send:
    port: str
    value: Expr


@dataclass(eq=False)
class Start:
    timer: str
    ticks: Expr


@dataclass(eq=False)
class Stop:
    timer: str


@dataclass(eq=False)
class Activate:
    module: str
    on: bool


@dataclass(eq=False)
class ExprStmt:
    expr: Expr


# ---- program structure ------------------------------------------------------------------
@dataclass(eq=False)
class Function:
    name: str
    params: list  # [(name, Type)]
    ret: Type
    body: list
    span: Span


@dataclass(eq=False)
class Port:
    name: str
    ty: Type
    span: Span
    init: object = None       # inputs: initial value (Lit value)
    resolve: str | None = None


@dataclass(eq=False)
class Var:
    name: str
    ty: Type
    init: object
    span: Span


@dataclass(eq=False)
class Rule:
    kind: str  # whenever | on | expire | every | always | machine
    span: Span
    cond: Expr | None = None
    port: str | None = None
    bind: str | None = None
    period: Expr | None = None
    body: list = field(default_factory=list)


@dataclass(eq=False)
class Transition:
    kind: str  # when | on | after
    target: int
    target_name: str
    span: Span
    cond: Expr | None = None
    port: str | None = None
    bind: str | None = None
    after: Expr | None = None
    body: list = field(default_factory=list)


@dataclass(eq=False)
class State:
    name: str
    span: Span
    entry: list
    during: list
    transitions: list


@dataclass(eq=False)
class Machine:
    span: Span
    states: list


@dataclass(eq=False)
class Behavior:
    name: str
    count: int          # 1 for a plain behavior
    replicated: bool
    module: str | None
    inputs: list        # [Port]
    outputs: list       # [Port]
    vars: list          # [Var]
    timers: list        # [str]
    rules: list         # [Rule]  (a machine is a Rule of kind "machine" with .machine)
    machine: Machine | None
    span: Span
    order: int = 0      # declaration order


@dataclass(eq=False)
class Module:
    name: str
    active: bool        # initially
    reset: bool         # re-initialised on activation
    vars: list          # [Var]
    behaviors: list     # [str]
    span: Span


@dataclass(eq=False)
class Source:
    """Where a message comes from: a sensor (or one element of it) or an output port."""
    kind: str            # sensor | out
    name: str            # sensor name or behavior name
    index: int | None    # sensor element or behavior instance
    port: str | None     # out: port name
    ty: Type = None
    span: Span = None
    elem: int | None = None  # out: one element of an array output

    def key(self):
        return (self.kind, self.name, self.index, self.port, self.elem)

    def text(self) -> str:
        if self.kind == "sensor":
            return self.name + ("" if self.index is None else f"[{self.index}]")
        inst = self.name + ("" if self.index is None else f"[{self.index}]")
        return f"{inst}.{self.port}" + ("" if self.elem is None else f"[{self.elem}]")


@dataclass(eq=False)
class Inbound:
    """One wire's arrival at a sink."""
    src: Source
    priority: int
    delayed: bool
    order: int
    span: Span


@dataclass(eq=False)
class Node:
    """A suppression or inhibition node on a port, with its window counter."""
    id: int
    kind: str            # suppress | inhibit
    control: Source
    ticks: Expr          # window length in ticks, evaluated when a control message arrives
    delayed: bool
    span: Span


@dataclass(eq=False)
class Sink:
    """Everything that decides what one input port, actuator element or output carries."""
    kind: str            # in | actuator | out | module
    name: str            # behavior, actuator or module name
    index: int | None    # instance or actuator element
    port: str | None
    ty: Type
    resolve: str | None = None
    inbound: list = field(default_factory=list)   # [Inbound], highest priority first
    nodes: list = field(default_factory=list)     # [Node], in declaration order

    def text(self) -> str:
        base = self.name + ("" if self.index is None else f"[{self.index}]")
        if self.kind == "module":
            return f"{base}.active"
        return f"{base}.{self.port}" if self.port else base


@dataclass(eq=False)
class Instance:
    behavior: str
    index: int | None
    order: int


@dataclass(eq=False)
class Program:
    name: str
    source: str
    hz: int
    types: list          # named types and array types to declare, dependencies first
    consts: list         # [(name, Type, value)] aggregate constants that need storage
    params: list         # [(name, Type, value, Span)]
    sensors: list        # [(name, Type, Span)]
    actuators: list      # [(name, Type, init, safe, resolve, Span)]
    functions: list      # [Function], callees first
    behaviors: list      # [Behavior]
    modules: list        # [Module]
    schedule: list       # [Instance] in execution order
    in_sinks: dict       # (behavior, index, port) -> Sink
    out_sinks: dict      # (behavior, index, port) -> Sink with nodes only
    act_sinks: list      # [Sink] for actuators (whole or per element)
    mod_sinks: list      # [Sink] module activation wires
    delayed_outputs: set  # {(behavior, index, port)} read by some delayed connection
    node_count: int = 0
    delayed_sensors: bool = False  # some delayed connection reads a sensor: keep last tick's
    tick_work: int = 0   # the most work units one tick can take (check/cost.py)


# ---- the stable text dump ---------------------------------------------------------------
def fmt_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, list):
        if v and all(x == v[0] for x in v) and len(v) > 3:
            return f"[{fmt_value(v[0])}; {len(v)}]"
        return "[" + ", ".join(fmt_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k}: {fmt_value(x)}" for k, x in v.items()) + "}"
    return str(v)


def fmt_expr(e: Expr) -> str:
    t = str(e.ty)
    if isinstance(e, Lit):
        return f"{fmt_value(e.value)}:{t}"
    if isinstance(e, Ref):
        if e.kind == "shared":
            return f"(shared.{e.access} {e.module}.{e.name})"
        return f"({e.kind} {e.name}):{t}" if e.kind != "index" else f"index:{t}"
    if isinstance(e, Unary):
        return f"({e.op}:{t} {fmt_expr(e.a)})"
    if isinstance(e, Binary):
        return f"({e.op}:{t} {fmt_expr(e.a)} {fmt_expr(e.b)})"
    if isinstance(e, Select):
        return f"(select:{t} {fmt_expr(e.c)} {fmt_expr(e.a)} {fmt_expr(e.b)})"
    if isinstance(e, Cast):
        return f"(as {t} {fmt_expr(e.a)})"
    if isinstance(e, FieldE):
        return f"(field {e.name} {fmt_expr(e.a)})"
    if isinstance(e, IndexE):
        return f"(index {fmt_expr(e.a)} {fmt_expr(e.i)})"
    if isinstance(e, Call):
        return f"(call {e.fn}:{t}" + "".join(" " + fmt_expr(a) for a in e.args) + ")"
    if isinstance(e, Builtin):
        return f"({e.name}:{t}" + "".join(" " + fmt_expr(a) for a in e.args) + ")"
    if isinstance(e, ArrayE):
        return "(array " + " ".join(fmt_expr(a) for a in e.elems) + ")"
    if isinstance(e, StructE):
        return f"({t}" + "".join(f" {n}={fmt_expr(a)}" for n, a in e.fields) + ")"
    if isinstance(e, Ticks):
        return f"(ticks {e.unit} {fmt_expr(e.value)})"
    raise TypeError(e)  # pragma: no cover


def fmt_stmts(stmts, ind: str) -> list[str]:
    out = []
    for s in stmts:
        if isinstance(s, Let):
            out.append(f"{ind}let {s.name}: {s.ty} = {fmt_expr(s.value)}")
        elif isinstance(s, Assign):
            out.append(f"{ind}set {fmt_expr(s.target)} = {fmt_expr(s.value)}")
        elif isinstance(s, If):
            out.append(f"{ind}if {fmt_expr(s.cond)}")
            out.extend(fmt_stmts(s.then, ind + "  "))
            if s.other:
                out.append(f"{ind}else")
                out.extend(fmt_stmts(s.other, ind + "  "))
        elif isinstance(s, For):
            out.append(f"{ind}for {s.var}: {s.ty} in {s.lo}..{s.hi}")
            out.extend(fmt_stmts(s.body, ind + "  "))
        elif isinstance(s, Return):
            out.append(f"{ind}return" + ("" if s.value is None else " " + fmt_expr(s.value)))
        elif isinstance(s, Send):
            out.append(f"{ind}send {s.port} {fmt_expr(s.value)}")
        elif isinstance(s, Start):
            out.append(f"{ind}start {s.timer} {fmt_expr(s.ticks)}")
        elif isinstance(s, Stop):
            out.append(f"{ind}stop {s.timer}")
        elif isinstance(s, Activate):
            out.append(f"{ind}{'activate' if s.on else 'deactivate'} {s.module}")
        elif isinstance(s, ExprStmt):
            out.append(f"{ind}do {fmt_expr(s.expr)}")
    return out


def fmt_source(s: Source, delayed=False) -> str:
    return s.text() + (" delayed" if delayed else "")


def dump(p: Program) -> str:
    """The IR as text: stable across runs, the main golden contract."""
    L = [f"program {p.name} at {p.hz} hz"]
    for t in p.types:
        from .types import ArrayT, EnumT, StructT
        if isinstance(t, StructT):
            L.append(f"struct {t.name} {{" + ", ".join(f"{n}: {ft}" for n, ft in t.fields) + "}")
        elif isinstance(t, EnumT):
            L.append(f"enum {t.name} {{" + ", ".join(t.members) + "}")
        elif isinstance(t, ArrayT):
            L.append(f"array {t}")
    for n, t, v in p.consts:
        L.append(f"const {n}: {t} = {fmt_value(v)}")
    for n, t, v, _s in p.params:
        L.append(f"param {n}: {t} = {fmt_value(v)}")
    for n, t, _s in p.sensors:
        L.append(f"sensor {n}: {t}")
    for n, t, init, safe, res, _s in p.actuators:
        extra = "" if safe is None else f" safe {fmt_value(safe)}"
        extra += "" if res is None else f" resolve {res}"
        L.append(f"actuator {n}: {t} = {fmt_value(init)}{extra}")
    for f in p.functions:
        L.append(f"fn {f.name}(" + ", ".join(f"{n}: {t}" for n, t in f.params) + f") -> {f.ret}")
        L.extend(fmt_stmts(f.body, "  "))
    for m in p.modules:
        flags = ("" if m.active else " inactive") + (" reset" if m.reset else "")
        L.append(f"module {m.name}{flags} [{', '.join(m.behaviors)}]")
        for v in m.vars:
            L.append(f"  var {v.name}: {v.ty} = {fmt_value(v.init)}")
    for b in p.behaviors:
        rep = f"[{b.count}]" if b.replicated else ""
        mod = f" in {b.module}" if b.module else ""
        L.append(f"behavior {b.name}{rep}{mod}")
        for x in b.inputs:
            res = f" resolve {x.resolve}" if x.resolve else ""
            L.append(f"  in {x.name}: {x.ty} = {fmt_value(x.init)}{res}")
        for x in b.outputs:
            L.append(f"  out {x.name}: {x.ty}")
        for v in b.vars:
            L.append(f"  var {v.name}: {v.ty} = {fmt_value(v.init)}")
        for t in b.timers:
            L.append(f"  timer {t}")
        for r in b.rules:
            if r.kind == "machine":
                L.append("  machine")
                for k, s in enumerate(b.machine.states):
                    L.append(f"    state {k} {s.name}")
                    if s.entry:
                        L.append("      entry")
                        L.extend(fmt_stmts(s.entry, "        "))
                    if s.during:
                        L.append("      during")
                        L.extend(fmt_stmts(s.during, "        "))
                    for t in s.transitions:
                        if t.kind == "when":
                            head = f"when {fmt_expr(t.cond)}"
                        elif t.kind == "on":
                            head = f"on {t.port}" + (f"({t.bind})" if t.bind else "")
                        else:
                            head = f"after {fmt_expr(t.after)}"
                        L.append(f"      {head} -> {t.target} {t.target_name}")
                        L.extend(fmt_stmts(t.body, "        "))
                continue
            if r.kind == "whenever":
                head = f"whenever {fmt_expr(r.cond)}"
            elif r.kind == "on":
                head = f"on {r.port}" + (f"({r.bind})" if r.bind else "")
            elif r.kind == "expire":
                head = f"on expire {r.port}"
            elif r.kind == "every":
                head = f"every {fmt_expr(r.period)}"
            else:
                head = "always"
            L.append(f"  {head}")
            L.extend(fmt_stmts(r.body, "    "))
    L.append("schedule")
    for inst in p.schedule:
        L.append(f"  {inst.order}: {inst.behavior}" +
                 ("" if inst.index is None else f"[{inst.index}]"))
    sinks = [p.in_sinks[k] for k in sorted(p.in_sinks, key=lambda k: (k[0], k[1] or 0, k[2]))]
    sinks += [p.out_sinks[k] for k in sorted(p.out_sinks, key=lambda k: (k[0], k[1] or 0, k[2]))]
    sinks += p.act_sinks + p.mod_sinks
    for s in sinks:
        if not s.inbound and not s.nodes:
            continue
        res = f" resolve {s.resolve}" if s.resolve else ""
        L.append(f"sink {s.kind} {s.text()}: {s.ty}{res}")
        for x in s.inbound:
            L.append(f"  from {fmt_source(x.src, x.delayed)} @{x.priority}")
        for n in s.nodes:
            L.append(f"  node {n.id} {n.kind} by {fmt_source(n.control, n.delayed)} "
                     f"for {fmt_expr(n.ticks)}")
    if p.delayed_outputs:
        L.append("delayed " + ", ".join(
            f"{b}{'' if i is None else f'[{i}]'}.{port}"
            for b, i, port in sorted(p.delayed_outputs, key=lambda k: (k[0], k[1] or 0, k[2]))))
    return "\n".join(L) + "\n"


# ---- traversal --------------------------------------------------------------------------
_NODES = (Expr, Let, Assign, If, For, Return, Send, Start, Stop, Activate, ExprStmt, Rule,
          Transition, State, Machine, Function, Node)


def children(x):
    """The IR nodes directly inside x (expressions, statements, rules, states); never spans,
    types or sources, so a walk costs the size of the IR and nothing more."""
    for v in vars(x).values():
        if isinstance(v, _NODES):
            yield v
        elif isinstance(v, list):
            for y in v:
                if isinstance(y, _NODES):
                    yield y
                elif isinstance(y, tuple):  # StructE fields: (name, Expr)
                    for z in y:
                        if isinstance(z, _NODES):
                            yield z


def walk(*roots):
    """Every IR node under the roots, each once per occurrence, depth first."""
    stack = list(roots)
    while stack:
        x = stack.pop()
        yield x
        stack.extend(children(x))
