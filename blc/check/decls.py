"""Declarations: the program's global names, their kinds, and their resolved types."""
from __future__ import annotations

from dataclasses import dataclass, field

from .. import ast as A
from ..diagnostics import Label
from ..types import (BUILTIN_TYPES, VOID, ArrayT, EnumT, StructT, Type, fixed_type)
from .code import Bad, CodeChecker, Scope
from .consteval import NotConst, evaluate


C_KEYWORDS = frozenset(
    "auto break case char const continue default do double else enum extern float for goto "
    "if inline int long register restrict return short signed sizeof static struct switch "
    "typedef union unsigned void volatile while _Bool _Complex _Imaginary".split())
MAX_CHAIN = 100  # deepest chain of definitions resolved recursively (bounds Python's stack)
GENERATED = frozenset("params sensors actuators state".split())
GENERATED_PREFIXES = ("b_", "m_", "arr_", "k_", "fn_")


@dataclass
class BehaviorInfo:
    name: str
    decl: A.Behavior
    module: str | None
    count: int = 1
    replicated: bool = False
    members: dict = field(default_factory=dict)   # name -> (kind, Type, Span)
    order: int = 0


@dataclass
class ModVar:
    name: str
    ty: Type
    decl: A.VarDecl


@dataclass
class ModuleInfo:
    name: str
    decl: A.ModuleDecl
    vars: dict = field(default_factory=dict)      # name -> ModVar


@dataclass
class FnInfo:
    name: str
    decl: A.FnDecl
    ret: Type = VOID
    calls: set = field(default_factory=set)
    call_spans: dict = field(default_factory=dict)


class Declarations:
    """Every top-level name of the program (all imported files together)."""

    def __init__(self, rep):
        self.rep = rep
        self.hz = 100
        self.name = None
        self.types: dict[str, A.Node] = {}
        self.consts: dict[str, A.ConstDecl] = {}
        self.params: dict[str, A.ParamDecl] = {}
        self.fns: dict[str, FnInfo] = {}
        self.sensors: dict[str, A.SensorDecl] = {}
        self.actuators: dict[str, A.ActuatorDecl] = {}
        self.behaviors: dict[str, BehaviorInfo] = {}
        self.modules: dict[str, ModuleInfo] = {}
        self.net: list = []                 # wires, suppressions, loops in source order
        self.where: dict[str, tuple[str, A.Node]] = {}   # name -> (kind, decl)
        self._types: dict[str, Type] = {}
        self._resolving: set = set()
        self._consts: dict[str, tuple] = {}
        self._const_busy: set = set()
        self._param_types: dict[str, Type] = {}
        self.shared_reads: list = []
        self.shared_writes: list = []
        self.code = CodeChecker(self, rep)

    # ---- collection --------------------------------------------------------------------
    def declare(self, kind: str, name: str, node: A.Node, table: dict, value=None):
        if name in self.where:
            prev_kind, prev = self.where[name]
            self.rep.error("BL0102", f"`{name}` is defined more than once", node.span,
                           label=f"{kind} `{name}` redefined here",
                           notes=[Label(prev.span, f"{prev_kind} `{name}` first defined here")])
            return False
        if name in BUILTIN_TYPES or fixed_type(name) is not None:
            self.rep.error("BL0102", f"`{name}` is a built-in type name", node.span)
            return False
        if not self.c_safe(name, kind, node.span):
            return False
        self.where[name] = (kind, node)
        table[name] = node if value is None else value
        return True

    def c_safe(self, name: str, kind: str, span) -> bool:
        """Names that appear verbatim in the generated C must not clash with C or with it."""
        if name in C_KEYWORDS:
            self.rep.error("BL0104", f"`{name}` is a keyword of C, where this {kind} appears "
                           "by name; choose another name", span)
            return False
        if kind == "type" and (name in GENERATED or name.startswith(GENERATED_PREFIXES)):
            self.rep.error("BL0104", f"type name `{name}` would clash with a name blc "
                           "generates in C; choose another name", span)
            return False
        return True

    def collect(self, unit: A.Unit):
        for it in unit.items:
            if isinstance(it, (A.TypeAlias, A.EnumDecl, A.StructDecl)):
                self.declare("type", it.name, it, self.types)
            elif isinstance(it, A.ConstDecl):
                self.declare("constant", it.name, it, self.consts)
            elif isinstance(it, A.ParamDecl):
                self.declare("parameter", it.name, it, self.params)
            elif isinstance(it, A.FnDecl):
                self.declare("function", it.name, it, self.fns, FnInfo(it.name, it))
            elif isinstance(it, A.SensorDecl):
                self.declare("sensor", it.name, it, self.sensors)
            elif isinstance(it, A.ActuatorDecl):
                self.declare("actuator", it.name, it, self.actuators)
            elif isinstance(it, A.Behavior):
                self.add_behavior(it, None)
            elif isinstance(it, A.ModuleDecl):
                mi = ModuleInfo(it.name, it)
                if self.declare("module", it.name, it, self.modules, mi):
                    for v in it.vars:
                        self.c_safe(v.name, "module variable", v.span)
                        if v.name in mi.vars:
                            self.rep.error("BL0102", f"module variable `{v.name}` is defined "
                                           "more than once", v.span)
                        mi.vars[v.name] = ModVar(v.name, None, v)
                    for b in it.behaviors:
                        self.add_behavior(b, it.name)
            elif isinstance(it, (A.Wire, A.Suppress, A.NetFor)):
                self.net.append(it)

    def add_behavior(self, b: A.Behavior, module):
        b.module = module
        info = BehaviorInfo(b.name, b, module, order=len(self.behaviors))
        self.declare("behavior", b.name, b, self.behaviors, info)

    def kind_of(self, name: str) -> str | None:
        ent = self.where.get(name)
        return ent[0] if ent else None

    def declared_note(self, name: str) -> list:
        ent = self.where.get(name)
        return [Label(ent[1].span, f"`{name}` is declared here")] if ent else []

    # ---- types -------------------------------------------------------------------------
    def resolve_type(self, t: A.Node) -> Type:
        if isinstance(t, A.ArrayType):
            elem = self.resolve_type(t.elem)
            n = self.code.const_int(t.size, Scope("const"), "array length", 1, 65535)
            return ArrayT(elem, n)
        return self.resolve_named(t.name, t.span)

    def resolve_named(self, name: str, span) -> Type:
        if name in BUILTIN_TYPES:
            return BUILTIN_TYPES[name]
        fx = fixed_type(name)
        if isinstance(fx, str):
            self.code.err("BL0103", f"`{name}` is not a valid fixed-point type", span,
                          notes=[fx])
        if fx is not None:
            return fx
        if name in self._types:
            return self._types[name]
        decl = self.types.get(name)
        if decl is None:
            what = self.kind_of(name)
            if what:
                self.code.err("BL0103", f"`{name}` is a {what}, not a type", span,
                              notes=self.declared_note(name))
            self.code.err("BL0101", f"unknown type `{name}`", span)
        if name in self._resolving:
            self.code.err("BL0103", f"type `{name}` contains itself", decl.span)
        if len(self._resolving) >= MAX_CHAIN:
            self.code.err("BL0005", f"type `{name}` is defined through more than {MAX_CHAIN} "
                          "other types", decl.span)
        self._resolving.add(name)
        try:
            if isinstance(decl, A.TypeAlias):
                t = self.resolve_type(decl.type)
            elif isinstance(decl, A.EnumDecl):
                names = [m for m, _ in decl.members]
                for i, (m, sp) in enumerate(decl.members):
                    if m in names[:i]:
                        self.code.err("BL0102", f"enum member `{m}` is listed twice", sp)
                if not names:
                    self.code.err("BL0202", f"enum `{name}` has no members", decl.span)
                t = EnumT(name, tuple(names))
            else:
                fields, seen = [], set()
                for fname, fty, sp in decl.fields:
                    if fname in C_KEYWORDS:
                        self.code.err("BL0104", f"`{fname}` is a keyword of C, where this "
                                      "field appears by name; choose another name", sp)
                    if fname in seen:
                        self.code.err("BL0102", f"field `{fname}` is defined twice", sp)
                    seen.add(fname)
                    fields.append((fname, self.resolve_type(fty)))
                if not fields:
                    self.code.err("BL0202", f"struct `{name}` has no fields", decl.span)
                t = StructT(name, tuple(fields))
        finally:
            self._resolving.discard(name)
        self._types[name] = t
        return t

    # ---- constants and parameters ------------------------------------------------------
    def const(self, name: str, span):
        if name in self._consts:
            return self._consts[name]
        decl = self.consts[name]
        if name in self._const_busy:
            self.code.err("BL0204", f"constant `{name}` depends on itself", decl.span)
        if len(self._const_busy) >= MAX_CHAIN:
            self.code.err("BL0005", f"constant `{name}` is defined through more than "
                          f"{MAX_CHAIN} other constants", decl.span)
        self._const_busy.add(name)
        try:
            t = self.resolve_type(decl.type)
            x = self.code.expect(self.code.expr(decl.value, Scope("const"), t), t,
                                 decl.value.span)
            try:
                v = evaluate(x)
            except NotConst:
                self.code.err("BL0204", f"the value of constant `{name}` must be known at "
                              "compile time", decl.value.span)
        finally:
            self._const_busy.discard(name)
        self._consts[name] = (t, v)
        return t, v

    def param_type(self, name: str) -> Type:
        if name not in self._param_types:
            self._param_types[name] = self.resolve_type(self.params[name].type)
        return self._param_types[name]

    def fn_sig(self, name: str):
        info = self.fns[name]
        ps = [(p.name, self.resolve_type(p.type)) for p in info.decl.params]
        ret = VOID if info.decl.ret is None else self.resolve_type(info.decl.ret)
        return ps, ret

    def value_of(self, e: A.Node, t: Type, what: str):
        """A declaration's compile-time initial value of type t."""
        x = self.code.expect(self.code.expr(e, Scope("const"), t), t, e.span)
        try:
            return evaluate(x)
        except NotConst:
            self.code.err("BL0204", f"the {what} must be known at compile time", e.span)

    def guard(self, fn, *args):
        try:
            return fn(*args)
        except Bad:
            return None
