"""A random generator of valid BL programs, for differential testing (tests/fuzz/diff.py).

`program(seed)` gives the text of one program: enums, a struct, constants, parameters, pure
functions, behaviors (some replicated, some in modules with `inactive`/`reset`) with inputs,
outputs, variables, timers, every kind of rule and machines, and a network of wires with
priorities, `resolve` modes, `delayed` wires, suppression and inhibition on inputs, outputs and
actuators, and module activation by statement and by wire. Every name is typed as it is made,
so almost every program is one blc accepts; the seed reproduces it.
"""
from __future__ import annotations

import random

INTS = {"i8": (-128, 127), "i16": (-32768, 32767), "i32": (-2**31, 2**31 - 1),
        "i64": (-2**63, 2**63 - 1), "u8": (0, 255), "u16": (0, 65535), "u32": (0, 2**32 - 1),
        "u64": (0, 2**64 - 1)}
FIXED = {"q8_8": 8, "q1_15": 15, "q16_16": 16, "q24_8": 8}
SCALARS = list(INTS) + ["bool"] + list(FIXED) + ["E"]
NUMERIC = list(INTS) + list(FIXED)


def is_int(t):
    return t in INTS


def is_fixed(t):
    return t in FIXED


class Gen:
    def __init__(self, seed: int, floats=False):
        """floats: False, True (f32 and f64 values too) or "f32" (f32 only: what the AVR build
        carries bit for bit, avr-gcc's double being binary32)."""
        self.r = random.Random(seed)
        self.floats = floats
        self.ftypes = ["f32"] if floats == "f32" else ["f32", "f64"] if floats else []
        self.scalars = SCALARS + self.ftypes
        self.lines: list[str] = []
        self.consts: dict = {}     # name -> type
        self.params: dict = {}
        self.fns: list = []        # (name, [(pname, ptype)], ret)
        self.uid = 0

    def name(self, base):
        self.uid += 1
        return f"{base}{self.uid}"

    def chance(self, p):
        return self.r.random() < p

    def ty(self, numeric=False):
        pool = NUMERIC + self.ftypes if numeric else self.scalars
        return self.r.choice(pool)

    # ---- literals --------------------------------------------------------------------
    def lit(self, t):
        r = self.r
        if t in INTS:
            lo, hi = INTS[t]
            v = r.choice([lo, hi, 0, 1, 2, 3, 7, -1, -5, 100, r.randint(lo, hi),
                          r.randint(max(lo, -300), min(hi, 300))])
            v = max(lo, min(hi, v))
            if v < 0:
                return f"({v})" if r.random() < 0.5 else f"-{-v}"
            return r.choice([str(v), hex(v)]) if v < 2**63 else str(v)
        if t == "bool":
            return r.choice(["true", "false"])
        if t in FIXED:
            f = FIXED[t]
            ib = {"q8_8": 8, "q1_15": 1, "q16_16": 16, "q24_8": 24}[t]
            top = 2 ** (ib - 1)
            raw = r.choice([r.randint(-top * 2**f, top * 2**f - 1), r.randint(-3 * 2**f, 3 * 2**f)
                            if ib > 2 else r.randint(-2**f, 2**f - 1), 2**(f - 1), 1])
            raw = max(-top * 2**f, min(top * 2**f - 1, raw))
            text = repr(raw / 2**f)
            return f"({text})" if raw < 0 else text
        if t == "E":
            return "E." + r.choice(["A", "B", "C"])
        if t in ("f32", "f64"):
            # zeros (division by them gives infinities and NaN), a subnormal f32, values whose
            # products overflow f32, and the plain ones
            return r.choice(["0.5", "1.25", "(-2.0)", "100.0", "0.1", "3.0", "0.0", "(-0.0)",
                             "1.0e-40", "3.0e38", "(-1.5e30)", "16777217.0", "0.3"])
        raise ValueError(t)

    # ---- expressions -----------------------------------------------------------------
    def expr(self, t, sc, depth=0):
        """A random expression of scalar type t over the names of scope sc."""
        r = self.r
        names = [n for n, nt in sc.items() if nt == t]
        if depth >= 3 or r.random() < 0.25:
            if names and r.random() < 0.7:
                return r.choice(names)
            return self.lit(t)
        if t == "bool":
            k = r.randrange(6)
            if k == 0:
                u = r.choice(NUMERIC + ["E"] + self.ftypes)
                op = r.choice(["==", "!=", "<", "<=", ">", ">="]) if u != "E" else \
                    r.choice(["==", "!="])
                return f"({self.anchored(u, sc, depth)} {op} {self.expr(u, sc, depth + 1)})"
            if k == 1:
                return f"({self.expr(t, sc, depth + 1)} {r.choice(['&&', '||'])} " \
                       f"{self.expr(t, sc, depth + 1)})"
            if k == 2:
                return f"!{self.atom(t, sc, depth)}"
            if k == 3:
                u = r.choice(list(INTS))
                return f"({self.anchored(u, sc, depth)} as bool)"
            if k == 4:
                return self.select(t, sc, depth)
            return self.leaf(t, sc)
        if t == "E":
            return self.select(t, sc, depth) if r.random() < 0.4 else self.leaf(t, sc)
        k = r.randrange(10)
        if k <= 2:
            ops = ["+", "-", "*", "/"] + (["%", "&", "|", "^"] if is_int(t) else [])
            return f"({self.expr(t, sc, depth + 1)} {r.choice(ops)} {self.expr(t, sc, depth + 1)})"
        if k == 3 and is_int(t):
            cnt = r.choice(["0", "1", "3", "7", "8", "15", "16", "31", "63", "64", "200"])
            if r.random() < 0.3:
                cnt = f"({self.atom('u8', sc, depth)} & 63)"
            return f"({self.anchored(t, sc, depth)} {r.choice(['<<', '>>'])} {cnt})"
        if k == 4:
            src = r.choice(NUMERIC + ["bool", "E"] + self.ftypes)
            if src == t:
                return self.atom(t, sc, depth)
            return f"({self.anchored(src, sc, depth)} as {t})"
        if k == 5:
            fn = r.choice(["min", "max", "clamp", "abs", "sat_add", "sat_sub"])
            if fn == "abs" and t.startswith("u"):
                fn = "min"
            if t in ("f32", "f64") and fn.startswith("sat"):
                fn = "max"
            n = {"clamp": 3, "abs": 1}.get(fn, 2)
            args = ", ".join([self.anchored(t, sc, depth)] +
                             [self.expr(t, sc, depth + 1) for _ in range(n - 1)])
            return f"{fn}({args})"
        if k == 6:
            return self.select(t, sc, depth)
        if k == 7:
            unary = ("-" if not t.startswith("u") else "") + ("~" if is_int(t) else "")
            if unary:
                return f"{r.choice(unary)}{self.atom(t, sc, depth)}"
        if k == 8:
            fns = [f for f in self.fns if f[2] == t]
            if fns and sc.get("#fn") != "yes":
                name, ps, _ret = r.choice(fns)
                return f"{name}(" + ", ".join(self.expr(pt, sc, depth + 1) for _pn, pt in ps) + ")"
        return self.leaf(t, sc)

    def anchored(self, t, sc, depth):
        """An expression of type t that has its type without a context: a name of type t or
        an operation on one, or a literal converted with `as`."""
        names = [n for n, nt in sc.items() if nt == t]
        if names and self.r.random() < 0.5:
            return self.r.choice(names) if self.r.random() < 0.7 else \
                f"({self.r.choice(names)} + {self.expr(t, sc, depth + 1)})" \
                if t not in ("bool", "E") else self.r.choice(names)
        if t in ("bool", "E"):
            return self.lit(t)
        return f"({self.lit(t)} as {t})"

    def index(self, sc):
        """An array index: a run-time integer, or a constant in range."""
        names = [n for n, nt in sc.items() if nt in INTS and not n.startswith("K")]
        if names and self.r.random() < 0.6:
            return self.r.choice(names)
        return self.r.choice(["0", "1", "2"])

    def atom(self, t, sc, depth):
        e = self.expr(t, sc, depth + 1)
        return e if e.startswith("(") or e.isidentifier() else f"({e})"

    def select(self, t, sc, depth):
        return f"({self.expr('bool', sc, depth + 1)} ? {self.expr(t, sc, depth + 1)} : " \
               f"{self.expr(t, sc, depth + 1)})"

    def leaf(self, t, sc):
        """A name of type t, an element of an array or field of a struct that holds one, or a
        literal."""
        r = self.r
        opts = [n for n, nt in sc.items() if nt == t]
        for n, nt in sc.items():
            if nt == f"[{t}; 3]":
                opts.append(f"{n}[{r.choice(['0', '2', '1'])}]")
                opts.append(f"{n}[{self.index(sc)}]")
            if nt == "S" and t in ("i16", "u8"):
                opts.append(f"{n}.{'x' if t == 'i16' else 'y'}")
        if t == "bool":
            opts += [f"fresh({n[6:]})" for n in sc if n.startswith("#port:")]
            opts += [n[7:] for n in sc if n.startswith("#timer:")]
        if opts and r.random() < 0.85:
            return r.choice(opts)
        return self.lit(t)

    # ---- statements ------------------------------------------------------------------
    def block(self, sc, targets, ctx, depth=0, n=None):
        """Statements; targets: {name: type} that may be assigned; ctx: what the block may do
        (`send`: {port: type}, `timers`, `modules`)."""
        r = self.r
        sc = dict(sc)
        out = []
        for _ in range(n if n is not None else r.randint(1, 3)):
            k = r.randrange(9)
            if k == 0 or k == 1:
                t = self.ty()
                name = self.name("l")
                out.append(f"let {name}: {t} = {self.expr(t, sc)};")
                sc[name] = t
                targets = {**targets, name: t}
            elif k == 2 and targets:
                name = r.choice(list(targets))
                t = targets[name]
                if t.startswith("["):
                    et = t[1:t.index(";")]
                    op = self.compound(et) if r.random() < 0.3 else "="
                    rhs = self.shift_count(sc) if op in ("<<=", ">>=") else self.expr(et, sc)
                    out.append(f"{name}[{self.index(sc)}] {op} {rhs};")
                elif t == "S":
                    out.append(f"{name}.x = {self.expr('i16', sc)};")
                elif t in NUMERIC + self.ftypes and r.random() < 0.4:
                    op = self.compound(t)
                    rhs = self.shift_count(sc) if op in ("<<=", ">>=") else self.expr(t, sc)
                    out.append(f"{name} {op} {rhs};")
                else:
                    out.append(f"{name} = {self.expr(t, sc)};")
            elif k == 3 and depth < 2:
                then = self.block(sc, targets, ctx, depth + 1)
                text = f"if {self.expr('bool', sc)} {{ {then} }}"
                if r.random() < 0.5:
                    text += f" else {{ {self.block(sc, targets, ctx, depth + 1)} }}"
                out.append(text)
            elif k == 4 and depth < 2:
                v = self.name("k")
                lo, hi = r.choice([(0, 3), (0, 4), (1, 3), (-2, 2)])
                # the bounds' type is the variable's (section 6): i32 for literals, or one
                # given with `as`
                kt = r.choice(["i32", "i32", "u8", "i16", "i64", "u16"] if lo >= 0 else
                              ["i32", "i8", "i64"])
                hi_text = str(hi) if kt == "i32" else f"({hi} as {kt})"
                body = self.block({**sc, v: kt}, targets, ctx, depth + 1)
                out.append(f"for {v} in {lo}..{hi_text} {{ {body} }}")
            elif k == 5 and ctx.get("send"):
                port, t = r.choice(list(ctx["send"].items()))
                out.append(f"send {port}({self.value(t, sc)});")
            elif k == 6 and ctx.get("timers"):
                tm = r.choice(ctx["timers"])
                if r.random() < 0.75:
                    unit = r.choice(["ticks", "ticks", "ms", "s"])
                    d = r.choice(["0", "1", "2", "3", "5", "-1", "20", "10"])
                    if unit == "s":
                        d = r.choice(["0", "1"])
                    if self.params and r.random() < 0.3:
                        pn = r.choice([p for p in self.params if self.params[p] in INTS] or ["1"])
                        d = f"({pn} % 7)" if pn != "1" else "1"
                    out.append(f"start {tm} for {d} {unit};")
                else:
                    out.append(f"stop {tm};")
            elif k == 7 and ctx.get("modules"):
                m = r.choice(ctx["modules"])
                out.append(f"{r.choice(['activate', 'deactivate'])} {m};")
            elif k == 8 and self.fns and sc.get("#fn") != "yes" and r.random() < 0.3:
                # a call as a statement: a function with no result, or one whose result
                # is not needed
                name, ps, _ret = r.choice(self.fns)
                out.append(f"{name}(" + ", ".join(self.expr(pt, sc) for _pn, pt in ps) + ");")
            else:
                if ctx.get("send"):
                    port, t = r.choice(list(ctx["send"].items()))
                    out.append(f"send {port}({self.value(t, sc)});")
                elif targets:
                    name = r.choice([n for n in targets if not targets[n].startswith("[")
                                     and targets[n] != "S"] or [None])
                    if name:
                        out.append(f"{name} = {self.expr(targets[name], sc)};")
        return " ".join(out)

    def compound(self, t):
        """An assignment operator for type t (section 6: += -= *= /= %= &= |= ^= <<= >>=)."""
        ops = ["+=", "-=", "*=", "/="]
        if is_int(t):
            ops += ["%=", "&=", "|=", "^=", "<<=", ">>="]
        return self.r.choice(ops)

    def shift_count(self, sc):
        """A shift count: a u8 literal, at or past the widths now and then, or a u8 value."""
        if self.r.random() < 0.3:
            return f"({self.atom('u8', sc, 2)} & 63)"
        return self.r.choice(["0", "1", "3", "7", "8", "15", "16", "31", "63", "64"])

    def value(self, t, sc):
        """A value of any type: scalars, `[T; 3]` arrays, the struct S."""
        if t.startswith("["):
            et = t[1:t.index(";")]
            names = [n for n, nt in sc.items() if nt == t]
            if names and self.r.random() < 0.5:
                return self.r.choice(names)
            if self.r.random() < 0.3:
                return f"[{self.expr(et, sc)}; 3]"
            return "[" + ", ".join(self.expr(et, sc) for _ in range(3)) + "]"
        if t == "S":
            return f"S(x: {self.expr('i16', sc)}, y: {self.expr('u8', sc)})"
        return self.expr(t, sc)

    # ---- the program -----------------------------------------------------------------
    def program(self) -> str:
        r = self.r
        L = self.lines
        L.append(f"program fz at {r.choice([100, 100, 50, 1000, 30])} hz;")
        L.append("enum E { A, B, C }")
        L.append("struct S { x: i16, y: u8 }")
        for _ in range(r.randint(0, 2)):
            t = r.choice(list(INTS) + list(FIXED) + ["bool"] + self.ftypes)
            n = self.name("K")
            L.append(f"const {n}: {t} = {self.lit(t)};")
            self.consts[n] = t
        for _ in range(r.randint(0, 3)):
            t = r.choice(list(INTS) + list(FIXED) + ["bool"] + self.ftypes)
            n = self.name("p")
            L.append(f"param {n}: {t} = {self.lit(t)};")
            self.params[n] = t
        # a constant table and a parameter array, indexed at run time (out of range reads
        # the zero value, section 6)
        if r.random() < 0.4:
            t = r.choice(["[i16; 3]", "[u8; 3]"])
            n = self.name("K" if r.random() < 0.5 else "p")
            L.append(f"{'const' if n.startswith('K') else 'param'} {n}: {t} = "
                     f"{self.value_lit(t)};")
            (self.consts if n.startswith("K") else self.params)[n] = t
        base = {**self.consts, **self.params}
        for _ in range(r.randint(0, 2)):
            ps = [(self.name("a"), r.choice(NUMERIC + ["bool"] + self.ftypes))
                  for _ in range(r.randint(1, 2))]
            ret = r.choice(NUMERIC + ["bool"] + self.ftypes)
            sc = {**base, **dict(ps), "#fn": "yes"}
            body = self.block(sc, dict(ps), {})
            n = self.name("f")
            if r.random() < 0.25:   # no result: called as a statement, may return early
                L.append(f"fn {n}(" + ", ".join(f"{a}: {t}" for a, t in ps) + f") {{ "
                         f"if {self.expr('bool', sc)} {{ return; }} {body} }}")
                self.fns.append((n, ps, None))
                continue
            L.append(f"fn {n}(" + ", ".join(f"{a}: {t}" for a, t in ps) + f") -> {ret} {{ "
                     f"{body} if {self.expr('bool', sc)} {{ return {self.expr(ret, sc)}; }} "
                     f"return {self.expr(ret, sc)}; }}")
            self.fns.append((n, ps, ret))

        # the outside world
        sensors = {}
        for _ in range(r.randint(1, 4)):
            t = r.choice(self.scalars + ["[i16; 3]", "[u8; 3]", "S"])
            sensors[self.name("s")] = t
        for n, t in sensors.items():
            L.append(f"sensor {n}: {t};")

        # behaviors: B[k] in order; wires from an earlier one are same-tick, later delayed
        modules = []
        for _ in range(r.randint(0, 2)):
            flags = " ".join(x for x in ("inactive", "reset") if r.random() < 0.5)
            modules.append((self.name("M"), flags))
        behs = []
        for bi in range(r.randint(2, 5)):
            name = self.name("B")
            count = r.choice([1, 1, 1, 2, 3])
            mod = r.choice([None, None] + [m for m, _f in modules])
            ins = {self.name("i"): r.choice(self.scalars + ["[i16; 3]", "S"])
                   for _ in range(r.randint(1, 3))}
            outs = {self.name("o"): r.choice(self.scalars + ["[i16; 3]"])
                    for _ in range(r.randint(1, 3))}
            behs.append(dict(name=name, count=count, mod=mod, ins=ins, outs=outs, order=bi))

        # wires into each input: sources of its type
        wires, resolves = [], {}
        def sources(t, bi):
            """(text, delayed?) of every source carrying type t, seen from behavior bi."""
            out = [(n, False) for n, st in sensors.items() if st == t]
            out += [(f"{n}[{k}]", False) for n, st in sensors.items() if st == f"[{t}; 3]"
                    for k in range(3)]
            for b in behs:
                for o, ot in b["outs"].items():
                    elems = [""] if ot == t else [f"[{k}]" for k in range(3)] \
                        if ot == f"[{t}; 3]" else []
                    for el in elems:
                        for k in range(b["count"]):
                            inst = b["name"] + (f"[{k}]" if b["count"] > 1 else "")
                            out.append((f"{inst}.{o}{el}", b["order"] >= bi))
            return out
        used_src = set()
        for b in behs:
            for port, t in b["ins"].items():
                for k in range(b["count"]):
                    inst = b["name"] + (f"[{k}]" if b["count"] > 1 else "")
                    srcs = sources(t, b["order"])
                    if not srcs:
                        continue
                    picks = r.sample(srcs, min(len(srcs), r.choice([1, 1, 1, 2, 3])))
                    prios = [r.choice([0, 1, 5, 200]) for _ in picks]
                    if len(set(prios)) < len(prios):
                        mode = self.resolve(t)
                        if mode is None:
                            prios = list(range(len(picks)))
                        else:
                            resolves[(b["name"], port)] = mode
                    for (src, late), pr in zip(picks, prios):
                        delayed = late or r.random() < 0.15
                        wires.append(f"wire {src} -> {inst}.{port} @ {pr}"
                                     f"{' delayed' if delayed else ''};")
                        used_src.add(src.split(".")[0].split("[")[0])
        # actuators: one for some outputs (every instance, by priority)
        acts = []
        for b in behs:
            for o, t in b["outs"].items():
                if r.random() < 0.8:
                    a = self.name("act")
                    safe = f" safe {self.value_lit(t)}" if r.random() < 0.3 else ""
                    init = f" = {self.value_lit(t)}" if r.random() < 0.5 else ""
                    res = ""
                    prios = [r.choice([0, 3, 9]) for _ in range(b["count"])]
                    if len(set(prios)) < len(prios):
                        mode = self.resolve(t)
                        if mode is None or t.startswith("["):
                            prios = list(range(b["count"]))
                        else:
                            res = f" resolve {mode}"
                    # an array actuator wired element by element now and then (output
                    # element k to actuator element k), which nodes on its elements need
                    elems = [f"[{j}]" for j in range(3)] if t.startswith("[") and \
                        r.random() < 0.4 else [""]
                    acts.append((a, t, elems != [""]))
                    L.append(f"actuator {a}: {t}{init}{safe}{res};")
                    for k in range(b["count"]):
                        inst = b["name"] + (f"[{k}]" if b["count"] > 1 else "")
                        for el in elems:
                            wires.append(f"wire {inst}.{o}{el} -> {a}{el} @ {prios[k]}"
                                         f"{' delayed' if r.random() < 0.1 else ''};")
        # suppression and inhibition nodes
        for _ in range(r.randint(0, 3)):
            kind = r.choice(["suppress", "inhibit"])
            b = r.choice(behs)
            k = r.randrange(b["count"])
            inst = b["name"] + (f"[{k}]" if b["count"] > 1 else "")
            where = r.random()
            if where < 0.25 and acts:
                # on an actuator, or one element of an array actuator; its controller may be
                # any source (actuators are evaluated after every behavior, section 14)
                a, t, by_elem = r.choice(acts)
                target, order = a, 99
                if by_elem:
                    target, t = f"{a}[{r.randrange(3)}]", t[1:t.index(";")]
            else:
                on_out = where < 0.45
                port, t = r.choice(list((b["outs"] if on_out else b["ins"]).items()))
                target, order = f"{inst}.{port}", b["order"]
            srcs = sources(t if kind == "suppress" else r.choice(self.scalars), order)
            srcs = [s for s in srcs if not s[0].startswith(inst + ".")]
            if not srcs:
                continue
            src, late = r.choice(srcs)
            d = r.choice(["1", "2", "3", "5", "0", "20 ms"]) 
            d = d if d.endswith("ms") else d + " ticks"
            wires.append(f"{kind} {target} {'with' if kind == 'suppress' else 'by'} {src} "
                         f"for {d}{' delayed' if late or r.random() < 0.2 else ''};")
        # module activation by wire
        for m, _f in modules:
            if r.random() < 0.5:
                srcs = sources("bool", 99)
                if srcs:
                    for src, _late in r.sample(srcs, min(len(srcs), r.choice([1, 2]))):
                        wires.append(f"wire {src} -> {m}.active @ {r.choice([0, 1, 4])}"
                                     f"{' delayed' if r.random() < 0.5 else ''};")

        # the behaviors' bodies, in their modules
        for m, flags in modules:
            mine = [b for b in behs if b["mod"] == m]
            mvars = {self.name("mv"): r.choice(list(INTS) + ["bool", "q8_8"])
                     for _ in range(r.randint(0, 2))}
            L.append(f"module {m} {flags} {{")
            for v, t in mvars.items():
                L.append(f"  var {v}: {t} = {self.lit(t)};")
            writer = next((b for b in mine if b["count"] == 1), None)
            for b in mine:
                L.append(self.behavior(b, resolves, [x for x, _f in modules], mvars,
                                       b is writer))
            L.append("}")
        for b in behs:
            if b["mod"] is None:
                L.append(self.behavior(b, resolves, [x for x, _f in modules], {}, False))
        L.extend(wires)
        return "\n".join(L) + "\n"

    def value_lit(self, t):
        if t.startswith("["):
            return f"[{self.lit(t[1:t.index(';')])}; 3]"
        if t == "S":
            return f"S(x: {self.lit('i16')}, y: {self.lit('u8')})"
        return self.lit(t)

    def resolve(self, t):
        if t == "bool":
            return self.r.choice(["or", "and", "first", "last"])
        if t in INTS or t in FIXED:
            return self.r.choice(["max", "min", "sum", "first", "last"])
        if t in ("f32", "f64"):
            return self.r.choice(["max", "min", "first", "last"])
        return self.r.choice(["first", "last"])

    def behavior(self, b, resolves, modules, mvars, writer) -> str:
        r = self.r
        name = b["name"]
        head = f"  behavior {name}" + (f"[{b['count']}]" if b["count"] > 1 else "") + " {"
        M = [head]
        sc = {**self.consts, **self.params}
        for m, t in mvars.items():
            sc[m] = t
        for p, t in b["ins"].items():
            res = f" resolve {resolves[(name, p)]}" if (name, p) in resolves else ""
            init = f" = {self.value_lit(t)}" if r.random() < 0.3 else ""
            M.append(f"    in {p}: {t}{init}{res};")
            sc[p] = t
            sc["#port:" + p] = "port"
        for p, t in b["outs"].items():
            M.append(f"    out {p}: {t};")
        vars_ = {}
        for _ in range(r.randint(0, 2)):
            t = r.choice(self.scalars + ["[i16; 3]", "S"])
            v = self.name("v")
            vars_[v] = t
            M.append(f"    var {v}: {t} = {self.value_lit(t)};")
        sc.update(vars_)
        timers = [self.name("t") for _ in range(r.randint(0, 2))]
        for t in timers:
            M.append(f"    timer {t};")
            sc["#timer:" + t] = "timer"
        if b["count"] > 1:
            sc["index"] = "u8"
        targets = dict(vars_)
        if writer:
            targets.update(mvars)
        ctx = {"send": b["outs"], "timers": timers, "modules": modules}
        ports = list(b["ins"])
        has_machine = False
        for _ in range(r.randint(1, 4)):
            k = r.randrange(7)
            if k == 0:
                M.append(f"    always {{ {self.block(sc, targets, ctx)} }}")
            elif k == 1:
                M.append(f"    whenever {self.expr('bool', sc)} {{ {self.block(sc, targets, ctx)} }}")
            elif k == 2 and ports:
                p = r.choice(ports)
                x = self.name("x")
                M.append(f"    on {p}({x}) {{ {self.block({**sc, x: b['ins'][p]}, targets, ctx)} }}")
            elif k == 3 and timers:
                M.append(f"    on expire {r.choice(timers)} {{ {self.block(sc, targets, ctx)} }}")
            elif k == 4:
                d = r.choice(["0", "1", "2", "3", "7", "-2", "30 ms"])
                d = d if d.endswith("ms") else d + " ticks"
                M.append(f"    every {d} {{ {self.block(sc, targets, ctx)} }}")
            elif k == 5 and not has_machine:
                has_machine = True
                M.append("    " + self.machine(sc, targets, ctx, ports, b["ins"]))
            else:
                M.append(f"    always {{ {self.block(sc, targets, ctx)} }}")
        M.append("  }")
        return "\n".join(M)

    def machine(self, sc, targets, ctx, ports, ins) -> str:
        r = self.r
        names = [self.name("St") for _ in range(r.randint(1, 3))]
        parts = ["machine {"]
        for s in names:
            body = [f"state {s} {{"]
            if r.random() < 0.5:
                body.append(f"entry {{ {self.block(sc, targets, ctx, n=1)} }}")
            if r.random() < 0.6:
                body.append(f"during {{ {self.block(sc, targets, ctx, n=1)} }}")
            for _ in range(r.randint(0, 2)):
                tgt = r.choice(names)
                k = r.randrange(3)
                act = f" {{ {self.block(sc, targets, ctx, n=1)} }}" if r.random() < 0.4 else ";"
                if k == 0:
                    body.append(f"when {self.expr('bool', sc)} -> {tgt}{act}")
                elif k == 1 and ports:
                    p = r.choice(ports)
                    if act == ";":
                        body.append(f"on {p} -> {tgt};")
                    else:
                        x = self.name("x")
                        act = f" {{ {self.block({**sc, x: ins[p]}, targets, ctx, n=1)} }}"
                        body.append(f"on {p}({x}) -> {tgt}{act}")
                else:
                    d = r.choice(['0 ticks', '1 tick', '2 ticks', '4 ticks', '15 ms'])
                    body.append(f"after {d} -> {tgt}{act}")
            body.append("}")
            parts.append(" ".join(body))
        parts.append("}")
        return " ".join(parts)


def program(seed: int, floats=False) -> str:
    return Gen(seed, floats).program()
