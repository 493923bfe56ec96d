"""Type checking of expressions and statements; the result is typed IR."""
from __future__ import annotations

import math

from .. import ast as A
from .. import ir
from ..diagnostics import Label, suggest
from ..types import (BOOL, F64, I32, I64, U8, U32, VOID, ArrayT, BoolT, EnumT, FixedT, FloatT,
                     IntT, StructT, Type, is_int, is_numeric, is_scalar)
from . import consteval
from .consteval import NotConst

ARITH = {"+": "add", "-": "sub", "*": "mul", "/": "div", "%": "mod"}
BITS = {"&": "band", "|": "bor", "^": "bxor"}
SHIFTS = {"<<": "shl", ">>": "shr"}
CMPS = {"==": "eq", "!=": "ne", "<": "lt", "<=": "le", ">": "gt", ">=": "ge"}
LOGIC = {"&&": "land", "||": "lor"}
BUILTINS = {"min": 2, "max": 2, "abs": 1, "clamp": 3, "sat_add": 2, "sat_sub": 2, "fresh": 1}
UNITS = {"tick": "ticks", "ticks": "ticks", "ms": "ms", "s": "s"}


class Bad(Exception):
    """An expression had an error, already reported; stops the cascade for this expression."""


class Scope:
    """What the names in a piece of code can mean."""

    def __init__(self, where: str, beh=None, fn=None, loops=None):
        self.where = where        # fn | rule | const | net
        self.beh = beh            # BehaviorInfo when checking a behavior's code
        self.fn = fn              # FnInfo when checking a function
        self.frames: list[dict] = [dict(loops or {})]

    def push(self):
        self.frames.append({})

    def pop(self):
        self.frames.pop()

    def bind(self, name: str, entry):
        self.frames[-1][name] = entry

    def lookup(self, name: str):
        for f in reversed(self.frames):
            if name in f:
                return f[name]
        return None


def adaptable(e) -> bool:
    """Literals (and `index`) take their type from the other operand or the context."""
    if isinstance(e, (A.IntLit, A.FloatLit, A.IndexKw)):
        return True
    if isinstance(e, A.Unary) and e.op in "-~":
        return adaptable(e.operand)
    if isinstance(e, A.Binary) and (e.op in ARITH or e.op in BITS):
        return adaptable(e.left) and adaptable(e.right)
    if isinstance(e, A.Select):
        return adaptable(e.then) and adaptable(e.other)
    return False


class CodeChecker:
    """Checks code against the program's declarations (given by `prog`, a check.Declarations)."""

    def __init__(self, prog, rep):
        self.p = prog
        self.rep = rep

    # ---- reporting ---------------------------------------------------------------------
    def err(self, code, msg, span, label="", notes=None):
        self.rep.error(code, msg, span, label, notes)
        raise Bad()

    def mismatch(self, want: Type, got: Type, span, what="expression"):
        self.err("BL0201", f"type mismatch: expected `{want}`, found `{got}`", span,
                 label=f"this {what} is `{got}`")

    def expect(self, e: ir.Expr, want: Type | None, span):
        if want is not None and e.ty != want:
            self.mismatch(want, e.ty, span)
        return e

    # ---- constants ---------------------------------------------------------------------
    def const_value(self, e: A.Node, scope: Scope, want: Type | None = None, what="value"):
        x = self.expr(e, scope, want)
        try:
            return x, consteval.evaluate(x)
        except NotConst:
            self.err("BL0204", f"the {what} must be known at compile time", e.span,
                     label="not a constant")
        except (OverflowError, ValueError, ZeroDivisionError, RecursionError):
            self.err("BL0204", f"the {what} cannot be computed at compile time", e.span)

    def const_int(self, e, scope, what, lo=None, hi=None) -> int:
        x, v = self.const_value(e, scope, None, what)
        if not is_int(x.ty):
            self.err("BL0201", f"the {what} must be an integer, found `{x.ty}`", e.span)
        if (lo is not None and v < lo) or (hi is not None and v > hi):
            rng = f"{lo}..{hi}" if hi is not None else f"at least {lo}"
            self.err("BL0203", f"the {what} is {v}, outside {rng}", e.span)
        return v

    # ---- types -------------------------------------------------------------------------
    def type(self, t: A.Node) -> Type:
        return self.p.resolve_type(t)

    # ---- expressions -------------------------------------------------------------------
    def expr(self, e, scope: Scope, want: Type | None = None) -> ir.Expr:
        return getattr(self, "x_" + type(e).__name__)(e, scope, want)

    def x_IntLit(self, e: A.IntLit, scope, want, negate=False):
        v = -e.value if negate else e.value
        if isinstance(want, IntT):
            if not want.lo <= v <= want.hi:
                self.err("BL0203", f"integer literal {v} does not fit in `{want}` "
                         f"({want.lo}..{want.hi})", e.span)
            return ir.Lit(want, v)
        if isinstance(want, FixedT):
            return self.fixed_lit(float(v), want, e.span)
        if isinstance(want, FloatT):
            return ir.Lit(want, consteval.round_float(want, float(v)))
        for t in (I32, I64, IntT(64, False)):
            if t.lo <= v <= t.hi:
                return ir.Lit(t, v)
        self.err("BL0203", f"integer literal {v} is too large for any integer type", e.span)

    def fixed_lit(self, v: float, t: FixedT, span):
        scaled = v * (1 << t.fbits)
        if math.isinf(scaled) or math.isnan(scaled):
            self.err("BL0203", f"literal {v:g} does not fit in `{t}`", span)
        raw = round(scaled)
        st = t.storage
        if raw == st.hi + 1:  # 1.0 as q1_15: the type's bound, which it cannot hold
            top = st.hi / (1 << t.fbits)
            self.rep.warning("BL0905", f"literal {v:g} is one step above the largest `{t}`; "
                             f"it becomes {top!r}", span,
                             notes=[f"`{t}` holds -{(st.hi + 1) / (1 << t.fbits):g} up to "
                                    f"{top!r}; write {top!r} to say so"])
            raw = st.hi
        if not st.lo <= raw <= st.hi:
            lo, hi = st.lo / (1 << t.fbits), st.hi / (1 << t.fbits)
            self.err("BL0203", f"literal {v:g} does not fit in `{t}` ({lo:g}..{hi:g})", span)
        return ir.Lit(t, raw)

    def x_FloatLit(self, e: A.FloatLit, scope, want, negate=False):
        v = -e.value if negate else e.value
        if math.isinf(v) or math.isnan(v):
            self.err("BL0203", f"number literal `{e.text}` is out of range", e.span)
        if isinstance(want, FixedT):
            return self.fixed_lit(v, want, e.span)
        if isinstance(want, FloatT):
            if want.bits == 32 and abs(v) > 3.4028234663852886e38:
                self.err("BL0203", f"number literal `{e.text}` is out of range for f32", e.span)
            return ir.Lit(want, consteval.round_float(want, v))
        if isinstance(want, IntT):
            self.err("BL0201", f"type mismatch: expected `{want}`, found a number with a "
                     "fraction", e.span, notes=["convert explicitly with `as`"])
        return ir.Lit(F64, v)

    def x_BoolLit(self, e, scope, want):
        return ir.Lit(BOOL, e.value)

    def x_IndexKw(self, e, scope, want):
        if scope.beh is None or not scope.beh.replicated:
            self.err("BL0103", "`index` is only defined inside a replicated behavior", e.span)
        t = want if isinstance(want, IntT) else U8
        return ir.Ref(t, "index", "index")

    def x_Name(self, e: A.Name, scope: Scope, want):
        ent = scope.lookup(e.name)
        if ent is not None:
            kind, ty = ent[0], ent[1]
            if kind == "loop":
                # network loop variables are compile-time values
                return ir.Lit(ty, ent[2])
            if len(ent) > 3:  # a `let`: it is read
                ent[3].read = True
            return ir.Ref(ty, kind, e.name)
        beh = scope.beh
        if beh is not None:
            m = beh.members.get(e.name)
            if m is not None:
                kind, ty, _span = m
                if kind == "out":
                    self.err("BL0103", f"`{e.name}` is an output port; it cannot be read",
                             e.span, notes=["send to it with `send " + e.name + "(...)`"])
                return ir.Ref(ty, kind, e.name)
            if beh.module is not None:
                mv = self.p.modules[beh.module].vars.get(e.name)
                if mv is not None:
                    ref = ir.Ref(mv.ty, "shared", e.name, module=beh.module)
                    self.p.shared_reads.append((beh.name, ref))
                    return ref
        c = self.p.consts.get(e.name)
        if c is not None:
            ty, value = self.p.const(e.name, e.span)
            if is_scalar(ty):
                return ir.Lit(ty, value)
            return ir.Ref(ty, "const", e.name, value=value)
        prm = self.p.params.get(e.name)
        if prm is not None:
            if scope.where == "const":
                self.err("BL0204", f"parameter `{e.name}` can change at run time; a constant "
                         "cannot depend on it", e.span)
            return ir.Ref(self.p.param_type(e.name), "param", e.name)
        self.unknown(e.name, e.span, scope)

    def unknown(self, name, span, scope):
        what = self.p.kind_of(name)
        if what:
            self.err("BL0103", f"`{name}` is a {what}, not a value", span,
                     notes=self.p.declared_note(name))
        self.err("BL0101", f"unknown name `{name}`", span, label="not found in this scope",
                 notes=_some(suggest(name, self.values_in_scope(scope))))

    def values_in_scope(self, scope) -> list:
        """Every name that code at this place can read."""
        names = [n for f in scope.frames for n in f]
        beh = scope.beh
        if beh is not None:
            names += [n for n, m in beh.members.items() if m[0] != "out"]
            if beh.module is not None:
                names += list(self.p.modules[beh.module].vars)
        return names + list(self.p.consts) + list(self.p.params)

    def x_Unary(self, e: A.Unary, scope, want):
        if e.op == "-" and isinstance(e.operand, (A.IntLit, A.FloatLit)):
            return getattr(self, "x_" + type(e.operand).__name__)(e.operand, scope, want,
                                                                  negate=True)
        if e.op == "+":
            a = self.expr(e.operand, scope, want)
            if not is_numeric(a.ty):
                self.err("BL0202", f"unary `+` needs a number, found `{a.ty}`", e.span)
            return a
        a = self.expr(e.operand, scope, want)
        if e.op == "-":
            if not is_numeric(a.ty) or (isinstance(a.ty, IntT) and not a.ty.signed):
                self.err("BL0202", f"cannot negate a value of type `{a.ty}`", e.span,
                         notes=["unsigned integers have no negation; subtract from 0 to wrap"]
                         if isinstance(a.ty, IntT) else None)
            return ir.Unary(a.ty, "neg", a)
        if e.op == "!":
            if a.ty != BOOL:
                self.err("BL0202", f"`!` needs a bool, found `{a.ty}`", e.span,
                         notes=["for bitwise complement use `~`"])
            return ir.Unary(BOOL, "not", a)
        if not is_int(a.ty):
            self.err("BL0202", f"`~` needs an integer, found `{a.ty}`", e.span)
        return ir.Unary(a.ty, "bnot", a)

    def operands(self, e, scope, want):
        """Type both sides of a binary operation so that they agree."""
        l_ad, r_ad = adaptable(e.left), adaptable(e.right)
        if l_ad and not r_ad:
            b = self.expr(e.right, scope, want)
            a = self.expr(e.left, scope, b.ty)
        else:
            a = self.expr(e.left, scope, want)
            b = self.expr(e.right, scope, a.ty)
        if a.ty != b.ty:
            self.err("BL0201", f"operands of `{e.op}` have different types: `{a.ty}` and "
                     f"`{b.ty}`", e.span, notes=["convert one side explicitly with `as`"])
        return a, b

    def x_Binary(self, e: A.Binary, scope, want):
        op = e.op
        if op in LOGIC:
            a = self.expr(e.left, scope, BOOL)
            b = self.expr(e.right, scope, BOOL)
            for x, side in ((a, e.left), (b, e.right)):
                if x.ty != BOOL:
                    self.err("BL0202", f"`{op}` needs bool operands, found `{x.ty}`", side.span)
            return ir.Binary(BOOL, LOGIC[op], a, b)
        if op in SHIFTS:
            a = self.expr(e.left, scope, want)
            if not is_int(a.ty):
                self.err("BL0202", f"`{op}` needs an integer on its left, found `{a.ty}`",
                         e.left.span)
            b = self.expr(e.right, scope, U8)
            if b.ty != U8:
                self.err("BL0201", f"a shift count is `u8`, found `{b.ty}`", e.right.span,
                         notes=["convert it with `as u8`"])
            return ir.Binary(a.ty, SHIFTS[op], a, b)
        if op in CMPS:
            a, b = self.operands(e, scope, None)
            t = a.ty
            if op in ("==", "!="):
                if not is_scalar(t):
                    self.err("BL0202", f"`{op}` compares scalars; `{t}` is not one", e.span)
            elif not is_numeric(t):
                self.err("BL0202", f"`{op}` needs numbers, found `{t}`", e.span)
            node = ir.Binary(BOOL, CMPS[op], a, b)
            why = tautology(node)
            if why is not None:
                node.always, reason = why
            if why is not None and reason is not None:
                self.rep.warning("BL0904", f"this comparison is always "
                                 f"{'true' if node.always else 'false'}", e.span,
                                 notes=[reason])
            return node
        a, b = self.operands(e, scope, want)
        t = a.ty
        if op in BITS:
            if not is_int(t):
                self.err("BL0202", f"`{op}` needs integers, found `{t}`", e.span,
                         notes=["for bools use `&&` and `||`"] if t == BOOL else None)
            return ir.Binary(t, BITS[op], a, b)
        if not is_numeric(t):
            self.err("BL0202", f"`{op}` needs numbers, found `{t}`", e.span)
        if op == "%" and not is_int(t):
            self.err("BL0202", f"`%` needs integers, found `{t}`", e.span)
        return ir.Binary(t, ARITH[op], a, b)

    def x_Select(self, e: A.Select, scope, want):
        c = self.expr(e.cond, scope, BOOL)
        if c.ty != BOOL:
            self.mismatch(BOOL, c.ty, e.cond.span, "condition")
        if adaptable(e.then) and not adaptable(e.other):
            b = self.expr(e.other, scope, want)
            a = self.expr(e.then, scope, b.ty)
        else:
            a = self.expr(e.then, scope, want)
            b = self.expr(e.other, scope, a.ty)
        if a.ty != b.ty:
            self.err("BL0201", f"the two choices have different types: `{a.ty}` and `{b.ty}`",
                     e.span)
        return ir.Select(a.ty, c, a, b)

    def x_Cast(self, e: A.Cast, scope, want):
        t = self.type(e.type)
        lit = e.operand.operand if isinstance(e.operand, A.Unary) and e.operand.op == "-" \
            else e.operand
        if isinstance(lit, A.FloatLit) and isinstance(t, FixedT):
            return self.expr(e.operand, scope, t)  # a literal rounds to the nearest step
        a = self.expr(e.operand, scope, _exact_type(e.operand) if is_numeric(t) else None)
        s = a.ty
        ok = (is_numeric(t) and (is_numeric(s) or s == BOOL or isinstance(s, EnumT))) \
            or (t == BOOL and is_int(s)) or s == t
        if not ok:
            self.err("BL0206", f"cannot convert `{s}` to `{t}`", e.span)
        if s == t:
            return a
        node = ir.Cast(t, a)
        if t == BOOL and is_int(s):
            # `x as bool` is C's `x != 0`: gcc warns of `(x | 31) != 0` as of the comparison
            why = tautology(ir.Binary(BOOL, "ne", a, ir.Lit(s, 0)))
            if why is not None and why[1] is not None:
                node.always = why[0]
                self.rep.warning("BL0904", f"this conversion to bool is always "
                                 f"{'true' if node.always else 'false'}", e.span,
                                 notes=[why[1]])
        return node

    def x_Field(self, e: A.Field, scope, want):
        if isinstance(e.base, A.Name) and scope.lookup(e.base.name) is None \
                and not (scope.beh and e.base.name in scope.beh.members):
            et = self.p.types.get(e.base.name)
            if et is not None:
                t = self.p.resolve_named(e.base.name, e.base.span)
                if isinstance(t, EnumT):
                    if e.name not in t.members:
                        self.err("BL0208", f"enum `{t.name}` has no member `{e.name}`",
                                 e.name_span, notes=_some(suggest(e.name, t.members)) or [
                                     "its members: " + ", ".join(t.members)])
                    return ir.Lit(t, t.members.index(e.name))
        a = self.expr(e.base, scope, None)
        if not isinstance(a.ty, StructT):
            self.err("BL0208", f"`{a.ty}` has no fields", e.name_span)
        ft = a.ty.field(e.name)
        if ft is None:
            fields = [n for n, _ in a.ty.fields]
            self.err("BL0208", f"struct `{a.ty.name}` has no field `{e.name}`", e.name_span,
                     notes=_some(suggest(e.name, fields)) or ["its fields: " + ", ".join(fields)])
        return ir.FieldE(ft, a, e.name)

    def x_Index(self, e: A.Index, scope, want):
        a = self.expr(e.base, scope, None)
        if not isinstance(a.ty, ArrayT):
            self.err("BL0202", f"`{a.ty}` cannot be indexed", e.base.span)
        i = self.expr(e.index, scope, None)
        if not is_int(i.ty):
            self.err("BL0201", f"an index is an integer, found `{i.ty}`", e.index.span)
        try:
            iv = consteval.evaluate(i)
        except NotConst:
            iv = None
        except Exception:
            iv = None
        if iv is not None and not 0 <= iv < a.ty.n:
            self.err("BL0209", f"index {iv} is out of range for `{a.ty}`", e.index.span)
        return ir.IndexE(a.ty.elem, a, i)

    def x_Call(self, e: A.Call, scope, want):
        if e.name in BUILTINS:
            return self.builtin(e, scope, want)
        st = self.p.types.get(e.name)
        if st is not None:
            t = self.p.resolve_named(e.name, e.name_span)
            if isinstance(t, StructT):
                return self.struct_lit(e, t, scope)
            self.err("BL0103", f"`{e.name}` is not a struct or function", e.name_span)
        fn = self.p.fns.get(e.name)
        if fn is None:
            what = self.p.kind_of(e.name)
            if what:
                self.err("BL0103", f"`{e.name}` is a {what}, not a function", e.name_span,
                         notes=self.p.declared_note(e.name))
            callable_ = list(self.p.fns) + list(BUILTINS) + [
                n for n, t in self.p.types.items() if isinstance(t, A.StructDecl)]
            self.err("BL0101", f"unknown name `{e.name}`", e.name_span,
                     label="not found in this scope",
                     notes=_some(suggest(e.name, callable_)))
        sig = self.p.fn_sig(e.name)
        if scope.where == "const":
            self.err("BL0204", "a function call cannot be evaluated at compile time", e.span)
        if len(e.args) != len(sig[0]):
            self.err("BL0205", f"`{e.name}` takes {len(sig[0])} argument(s), "
                     f"{len(e.args)} given", e.span, notes=self.p.declared_note(e.name))
        args = []
        for arg, (pname, pt) in zip(e.args, sig[0]):
            if arg.name is not None:
                self.err("BL0205", "function arguments are positional", arg.span)
            args.append(self.expect(self.expr(arg.value, scope, pt), pt, arg.value.span))
        if scope.fn is not None:
            scope.fn.calls.add(e.name)
            scope.fn.call_spans.setdefault(e.name, e.span)
        return ir.Call(sig[1], e.name, args)

    def struct_lit(self, e: A.Call, t: StructT, scope):
        given = {}
        for arg in e.args:
            if arg.name is None:
                self.err("BL0205", f"fields of `{t.name}` are given by name: "
                         f"`{t.name}({t.fields[0][0] if t.fields else 'x'}: ...)`", arg.span)
            ft = t.field(arg.name)
            if ft is None:
                fields = [n for n, _ in t.fields]
                self.err("BL0208", f"struct `{t.name}` has no field `{arg.name}`", arg.span,
                         notes=_some(suggest(arg.name, fields))
                         or ["its fields: " + ", ".join(fields)])
            if arg.name in given:
                self.err("BL0102", f"field `{arg.name}` given twice", arg.span)
            given[arg.name] = self.expect(self.expr(arg.value, scope, ft), ft, arg.value.span)
        missing = [n for n, _ in t.fields if n not in given]
        if missing:
            self.err("BL0205", f"missing field(s) of `{t.name}`: {', '.join(missing)}", e.span)
        return ir.StructE(t, [(n, given[n]) for n, _ in t.fields])

    def builtin(self, e: A.Call, scope, want):
        n = BUILTINS[e.name]
        if len(e.args) != n:
            self.err("BL0205", f"`{e.name}` takes {n} argument(s), {len(e.args)} given", e.span)
        for arg in e.args:
            if arg.name is not None:
                self.err("BL0205", "builtin arguments are positional", arg.span)
        if e.name == "fresh":
            arg = e.args[0].value
            beh = scope.beh
            if not (isinstance(arg, A.Name) and beh and beh.members.get(arg.name, ("",))[0] == "in"):
                self.err("BL0103", "`fresh` takes an input port of this behavior", arg.span)
            return ir.Builtin(BOOL, "fresh", [ir.Ref(beh.members[arg.name][1], "in", arg.name)])
        vals = [x.value for x in e.args]
        # type the first non-literal argument first; the rest follow it
        order = sorted(range(n), key=lambda k: adaptable(vals[k]))
        typed: dict[int, ir.Expr] = {}
        t = want if is_numeric(want) else None
        for k in order:
            x = self.expr(vals[k], scope, t)
            t = x.ty if t is None else t
            typed[k] = self.expect(x, t, vals[k].span)
        if not is_numeric(t):
            self.err("BL0202", f"`{e.name}` needs numbers, found `{t}`", e.span)
        if e.name in ("sat_add", "sat_sub") and not isinstance(t, (IntT, FixedT)):
            self.err("BL0202", f"`{e.name}` needs integers or fixed point, found `{t}`", e.span)
        if e.name == "abs" and isinstance(t, IntT) and not t.signed:
            self.err("BL0202", f"`abs` of an unsigned `{t}` is the value itself", e.span)
        return ir.Builtin(t, e.name, [typed[k] for k in range(n)])

    def x_ArrayLit(self, e: A.ArrayLit, scope, want):
        if not e.elems:
            self.err("BL0202", "an array literal needs at least one element", e.span,
                     notes=["write `[x; N]` for N copies of x"])
        et = want.elem if isinstance(want, ArrayT) else None
        elems = []
        for x in e.elems:
            v = self.expr(x, scope, et)
            et = v.ty if et is None else et
            elems.append(self.expect(v, et, x.span))
        if isinstance(want, ArrayT) and want.elem == et and want.n != len(elems):
            self.err("BL0201", f"type mismatch: expected `{want}`, found {len(elems)} "
                     "element(s)", e.span)
        return ir.ArrayE(ArrayT(et, len(elems)), elems)

    def x_ArrayRep(self, e: A.ArrayRep, scope, want):
        n = self.const_int(e.count, scope, "repeat count", 1, 65535)
        et = want.elem if isinstance(want, ArrayT) else None
        v = self.expr(e.elem, scope, et)
        if et is not None:
            self.expect(v, et, e.elem.span)
        return ir.ArrayE(ArrayT(v.ty, n), [v] * n)

    def duration(self, d: A.Duration, scope) -> ir.Expr:
        unit = UNITS.get(d.unit)
        if unit is None:
            self.err("BL0601", f"unknown time unit `{d.unit}`", d.unit_span,
                     notes=["durations are in `ticks`, `ms` or `s`"])
        v = self.expr(d.value, scope, None)
        if not is_int(v.ty):
            self.err("BL0201", f"a duration is an integer, found `{v.ty}`", d.value.span)
        t = ir.Ticks(U32, v, unit, self.p.hz)
        try:
            return ir.Lit(U32, consteval.evaluate(t))
        except NotConst:
            return t

    # ---- statements --------------------------------------------------------------------
    def block(self, stmts, scope: Scope) -> list:
        scope.push()
        out = []
        for s in stmts:
            try:
                out.append(self.stmt(s, scope))
            except Bad:
                pass
        for name, ent in scope.frames[-1].items():
            if len(ent) > 3 and not ent[3].read:
                self.rep.warning("BL0903", f"local `{name}` is never read", ent[2],
                                 notes=["remove the `let`, or use its value"])
        scope.pop()
        return out

    def stmt(self, s, scope: Scope):
        return getattr(self, "s_" + type(s).__name__)(s, scope)

    def s_Let(self, s: A.Let, scope):
        t = self.type(s.type)
        v = self.expect(self.expr(s.value, scope, t), t, s.value.span)
        # one block holds a name once; a function's parameters and a rule's bound message
        # belong to its outermost block (an inner block may shadow them)
        prev = scope.frames[-1].get(s.name)
        if prev is None and len(scope.frames) == 2:
            prev = scope.frames[0].get(s.name)
        if prev is not None and prev[0] == "local":
            self.err("BL0102", f"`{s.name}` is already defined in this block", s.span,
                     notes=[Label(prev[2], "first defined here"),
                            "give the new local another name, or assign the old one"])
        node = ir.Let(s.name, t, v, read=False)
        scope.bind(s.name, ("local", t, s.span, node))
        return node

    def s_Assign(self, s: A.Assign, scope):
        target = self.lvalue(s.target, scope)
        if s.op == "=":
            v = self.expect(self.expr(s.value, scope, target.ty), target.ty, s.value.span)
            if ir.fmt_expr(v) == ir.fmt_expr(target):
                self.rep.warning("BL0906", "this assignment gives a value to itself", s.span,
                                 notes=["it changes nothing"])
                return ir.ExprStmt(v)  # a read, as the C has it: `(void)x;`
            return ir.Assign(target, v)
        op = s.op[:-1]
        fake = A.Binary(s.span, op, s.target, s.value)
        v = self.expr(fake, scope, target.ty)
        return ir.Assign(target, self.expect(v, target.ty, s.span))

    def lvalue(self, e, scope) -> ir.Expr:
        root = e
        path_index = None
        while isinstance(root, (A.Field, A.Index)):
            if isinstance(root, A.Index) and isinstance(root.base, A.Name):
                path_index = root.index
            root = root.base
        if not isinstance(root, A.Name):
            self.err("BL0207", "cannot assign to this expression", e.span)
        ent = scope.lookup(root.name)
        beh = scope.beh
        if ent is None and beh is not None:
            m = beh.members.get(root.name)
            if m is not None and m[0] != "var":
                what = {"in": "an input port", "out": "an output port", "timer": "a timer"}[m[0]]
                note = [f"send to it with `send {root.name}(...)`"] if m[0] == "out" else None
                self.err("BL0207", f"cannot assign to `{root.name}`: it is {what}", root.span,
                         notes=note)
        elif ent is not None and ent[0] == "loop":
            self.err("BL0207", f"cannot assign to loop variable `{root.name}`", root.span)
        if ent is None and (beh is None or root.name not in beh.members):
            if beh is not None and beh.module is not None \
                    and root.name in self.p.modules[beh.module].vars:
                indexed = isinstance(path_index, A.IndexKw)
                self.p.shared_writes.append((beh.name, beh.module, root.name, indexed, e.span))
            elif root.name in self.p.consts or root.name in self.p.params:
                kind = "constant" if root.name in self.p.consts else "parameter"
                self.err("BL0207", f"cannot assign to {kind} `{root.name}`", root.span,
                         notes=["parameters are changed from outside, between ticks"]
                         if kind == "parameter" else None)
        let = ent[3] if ent is not None and len(ent) > 3 else None
        was = let.read if let is not None else None
        target = self.expr(e, scope, None)
        if let is not None:  # writing a local is not reading it
            let.read = was
        self.mark_cur(target)
        return target

    def mark_cur(self, target):
        while isinstance(target, (ir.FieldE, ir.IndexE)):
            target = target.a
        if isinstance(target, ir.Ref) and target.kind == "shared":
            target.access = "cur"

    def s_ExprStmt(self, s: A.ExprStmt, scope):
        if not isinstance(s.expr, A.Call):
            self.err("BL0211", "this expression does nothing", s.span,
                     notes=["only a call can stand alone as a statement"])
        return ir.ExprStmt(self.expr(s.expr, scope, None))

    def s_If(self, s: A.If, scope):
        c = self.expr(s.cond, scope, BOOL)
        if c.ty != BOOL:
            self.mismatch(BOOL, c.ty, s.cond.span, "condition")
        then = self.block(s.then, scope)
        other = self.block(s.other, scope) if s.other is not None else []
        return ir.If(c, then, other)

    def s_For(self, s: A.For, scope):
        if adaptable(s.lo) and not adaptable(s.hi):  # `0..n`: the literal takes n's type
            hi_e = self.expr(s.hi, scope, None)
            lo_e = self.expr(s.lo, scope, hi_e.ty)
        else:
            lo_e = self.expr(s.lo, scope, None)
            hi_e = self.expr(s.hi, scope, lo_e.ty)
        if not is_int(lo_e.ty) or lo_e.ty != hi_e.ty:
            self.err("BL0201", f"loop bounds must be integers of one type, found `{lo_e.ty}` "
                     f"and `{hi_e.ty}`", s.span)
        try:
            lo = consteval.evaluate(lo_e)
            hi = consteval.evaluate(hi_e)
        except NotConst:
            self.err("BL0204", "loop bounds must be known at compile time (so that a tick's "
                     "time is bounded)", s.lo.span.to(s.hi.span))
        scope.push()
        scope.bind(s.var, ("local", lo_e.ty, s.span))
        body = self.block(s.body, scope)
        scope.pop()
        return ir.For(s.var, lo_e.ty, lo, hi, body)

    def s_Return(self, s: A.Return, scope):
        if scope.fn is None:
            self.err("BL0211", "`return` is only allowed in a function", s.span)
        ret = scope.fn.ret
        if s.value is None:
            if ret != VOID:
                self.err("BL0201", f"this function returns `{ret}`; `return` needs a value",
                         s.span)
            return ir.Return(None)
        if ret == VOID:
            self.err("BL0201", "this function returns nothing", s.value.span)
        return ir.Return(self.expect(self.expr(s.value, scope, ret), ret, s.value.span))

    def in_behavior(self, s, scope, what):
        if scope.beh is None:
            self.err("BL0211", f"`{what}` is only allowed in a behavior's rules", s.span,
                     notes=["functions are pure: they compute a value and touch no port"])
        return scope.beh

    def s_Send(self, s: A.Send, scope):
        beh = self.in_behavior(s, scope, "send")
        m = beh.members.get(s.port)
        if m is None or m[0] != "out":
            if m is not None:
                self.err("BL0103", f"`{s.port}` is not an output port of `{beh.name}`",
                         s.port_span, notes=[Label(m[2], "declared here")])
            outs = [n for n, m in beh.members.items() if m[0] == "out"]
            self.err("BL0101", f"`{beh.name}` has no output port `{s.port}`", s.port_span,
                     notes=_some(suggest(s.port, outs)))
        t = m[1]
        return ir.Send(s.port, self.expect(self.expr(s.value, scope, t), t, s.value.span))

    def timer(self, s, scope, name):
        beh = self.in_behavior(s, scope, "start" if isinstance(s, A.StartTimer) else "stop")
        m = beh.members.get(name)
        if m is None or m[0] != "timer":
            timers = [n for n, m in beh.members.items() if m[0] == "timer"]
            self.err("BL0101", f"`{beh.name}` has no timer `{name}`", s.span,
                     notes=_some(suggest(name, timers)))

    def s_StartTimer(self, s: A.StartTimer, scope):
        self.timer(s, scope, s.timer)
        return ir.Start(s.timer, self.duration(s.duration, scope))

    def s_StopTimer(self, s: A.StopTimer, scope):
        self.timer(s, scope, s.timer)
        return ir.Stop(s.timer)

    def s_Activate(self, s: A.Activate, scope):
        self.in_behavior(s, scope, "activate" if s.on else "deactivate")
        if s.module not in self.p.modules:
            self.err("BL0101", f"unknown module `{s.module}`", s.span,
                     notes=_some(suggest(s.module, self.p.modules)))
        return ir.Activate(s.module, s.on)


# ---- comparisons whose result the types decide (BL0904) ----------------------------------
COMPARE = {"eq": lambda a, b: a == b, "ne": lambda a, b: a != b, "lt": lambda a, b: a < b,
           "le": lambda a, b: a <= b, "gt": lambda a, b: a > b, "ge": lambda a, b: a >= b}


def _range(e: ir.Expr):
    """(lo, hi) that the integer value of e (storage count for fixed point and enums) surely
    lies in, as tight as a C compiler sees it: a widening conversion keeps its operand's
    range; None for floats."""
    t = e.ty
    if isinstance(t, BoolT):
        return 0, 1
    if isinstance(e, ir.Cast) and isinstance(t, IntT):
        s = e.a.ty
        inner = _range(e.a) if isinstance(s, (IntT, BoolT, EnumT)) else None
        if inner is not None and t.lo <= inner[0] and inner[1] <= t.hi:
            return inner
    st = consteval.storage(t)
    return (st.lo, st.hi) if st is not None else None


def _cconst(e: ir.Expr):
    """The value of e when a C compiler's front end folds it to a constant (a literal, bitwise
    operations on constants, `x ^ x`, `x & 0`, a select on a constant condition or with two
    equal constant arms, a widening conversion of one); else None."""
    if isinstance(e, ir.Lit):
        return e.value if isinstance(e.value, (int, bool)) else None
    if isinstance(e, ir.Unary) and e.op == "not":
        v = _cconst(e.a)
        return None if v is None else not v
    st = consteval.storage(e.ty)
    if st is None and not isinstance(e, ir.Select):
        return None
    if isinstance(e, ir.Unary) and e.op == "bnot":
        v = _cconst(e.a)
        return None if v is None else st.wrap(~v)
    if isinstance(e, ir.Binary) and e.op in ("band", "bor", "bxor"):
        x, y = _cconst(e.a), _cconst(e.b)
        if x is not None and y is not None:
            return st.wrap({"band": x & y, "bor": x | y, "bxor": x ^ y}[e.op])
        if e.op == "bxor" and ir.fmt_expr(e.a) == ir.fmt_expr(e.b):
            return 0
        if e.op == "band" and 0 in (x, y):
            return 0
        if e.op == "bor" and st.wrap(-1) in (x, y):
            return st.wrap(-1)
        return None
    if isinstance(e, ir.Select):
        c = _cconst(e.c)
        if c is not None:
            return _cconst(e.a if c else e.b)
        # whatever the condition, gcc folds `c ? 0u : 0u` to its one arm (make fuzz, seed 599152950)
        x, y = _cconst(e.a), _cconst(e.b)
        return x if x is not None and x == y and type(x) is type(y) else None
    if isinstance(e, ir.Cast) and isinstance(e.ty, IntT) and isinstance(e.a.ty, (IntT, EnumT, BoolT)):
        v = _cconst(e.a)
        s = IntT(8, False) if isinstance(e.a.ty, BoolT) else consteval.storage(e.a.ty)
        v = int(v) if v is not None else None
        if v is not None and e.ty.lo <= v <= e.ty.hi and (
                e.ty.signed and (e.ty.bits > s.bits or (s.signed and e.ty.bits == s.bits))
                or (not e.ty.signed and not s.signed and e.ty.bits >= s.bits)):
            return v
    return None


def tautology(node: ir.Binary):
    """(value, reason) for a comparison that is always true or always false: a constant
    outside or at the edge of the other side's range, a masked value compared with a constant
    it cannot equal, or a value compared with itself; else None."""
    op, a, b = node.op, node.a, node.b
    if isinstance(a.ty, FloatT):
        return None
    if _cconst(a) is None and ir.fmt_expr(a) == ir.fmt_expr(b):
        return op in ("eq", "le", "ge"), "both sides are the same expression"
    ca, cb = _cconst(a), _cconst(b)
    if ca is not None and cb is not None:  # constant: computed here (gcc still warns of
        return COMPARE[op](ca, cb), None    # `UINT64_C(5) >= UINT64_C(0)`), no warning
    if (ca is None) == (cb is None) or isinstance(a.ty, BoolT):
        return None
    if ca is not None:  # constant first: mirror it
        a, b, cb = b, a, ca
        op = {"lt": "gt", "gt": "lt", "le": "ge", "ge": "le"}.get(op, op)
    c = cb
    if not isinstance(c, int) or isinstance(c, bool):
        return None
    if op in ("eq", "ne") and isinstance(a, ir.Binary) and a.op in ("band", "bor"):
        m = _cconst(a.b)
        m = _cconst(a.a) if m is None else m
        st = consteval.storage(a.ty)
        if m is not None and st is not None:
            mask, k = (1 << st.bits) - 1, c
            bad = (k & ~m & mask) if a.op == "band" else (m & ~k & mask)
            if bad:
                word = "`&`" if a.op == "band" else "`|`"
                return op == "ne", f"a value {word} {m} can never be {k}"
    r = _range(a)
    if r is None:
        return None
    lo, hi = r
    tname = str(a.ty)
    facts = {"lt": (hi < c, lo >= c), "le": (hi <= c, lo > c), "gt": (lo > c, hi <= c),
             "ge": (lo >= c, hi < c), "eq": (False, c < lo or c > hi),
             "ne": (c < lo or c > hi, False)}
    yes, no = facts[op]
    if yes or no:
        return bool(yes), f"the other side is `{tname}`, whose values lie in {lo}..{hi}"
    return None


def _exact(e):
    """The exact integer value of a literal-only expression (no wrapping), the largest
    magnitude met on the way; None when it is not one."""
    if isinstance(e, A.IntLit):
        return e.value, abs(e.value)
    if isinstance(e, A.Unary) and e.op in "-~":
        x = _exact(e.operand)
        if x is None:
            return None
        v = -x[0] if e.op == "-" else ~x[0]
        return v, max(x[1], abs(v))
    if isinstance(e, A.Binary) and (e.op in ARITH or e.op in BITS):
        x, y = _exact(e.left), _exact(e.right)
        if x is None or y is None:
            return None
        a, b = x[0], y[0]
        if e.op in "/%" and b == 0:
            return None
        if e.op == "/":
            v = abs(a) // abs(b) * (1 if (a < 0) == (b < 0) else -1)
        elif e.op == "%":
            v = a - b * (abs(a) // abs(b) * (1 if (a < 0) == (b < 0) else -1))
        else:
            v = {"+": a + b, "-": a - b, "*": a * b, "&": a & b, "|": a | b, "^": a ^ b}[e.op]
        return v, max(x[1], y[1], abs(v))
    if isinstance(e, A.Binary) and e.op in ("<<", ">>"):
        # a literal count: the shifted value, exactly (a count past 63 leaves it to the
        # operand's own type, whose shift gives 0 or the sign, section 5.2)
        x, y = _exact(e.left), _exact(e.right)
        if x is None or y is None or not 0 <= y[0] <= 63:
            return None
        v = x[0] << y[0] if e.op == "<<" else x[0] >> y[0]
        return v, max(x[1], abs(v))
    return None


def _exact_type(e):
    """The type a literal-only operand of `as` is computed in: i32, or i64 when a value on the
    way needs it, so that `(2147483647 + 1) as i64` is 2147483648 (language.md, 5.4)."""
    x = _exact(e)
    if x is None or x[1] <= I32.hi:
        return None
    return I64 if x[1] <= I64.hi else None


def _some(note) -> list:
    """A list of the note, or none: for `notes=` of a suggestion that may not exist."""
    return [] if note is None else [note]
