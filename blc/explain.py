"""`blc explain`: from a recorded trace, why one instance got (or sent) what it did in one tick,
with the values delivered; or, over the trace, who won each of its ports how often, with which
values, when the winner changed, and when each node's window was open."""
from __future__ import annotations

import argparse
import csv
import math
import re
import sys

from . import ir
from .types import BoolT, EnumT, FixedT, IntT


class ExplainError(Exception):
    """A user error: a missing column, an unknown instance, a tick outside the trace."""


def const_ticks(e: ir.Expr, params: dict | None = None) -> int | None:
    """A window length in ticks when it is a constant or a parameter (at its default);
    None for anything else."""
    if isinstance(e, ir.Ticks):
        v = e.value.value if isinstance(e.value, ir.Lit) else None
        if isinstance(e.value, ir.Ref) and e.value.kind in ("param", "const"):
            v = (params or {}).get(e.value.name, e.value.value)
        if not isinstance(v, int) or isinstance(v, bool):
            return None
        if e.unit in ("ticks", "tick"):
            n = v
        elif e.unit == "ms":
            n = math.ceil(v * e.hz / 1000)
        else:
            n = v * e.hz
        return max(1, n)
    if isinstance(e, ir.Lit) and isinstance(e.value, int):
        return max(1, e.value)
    return None


def _scalar(t) -> bool:
    """Types whose values the trace carries (the hook's int64): not aggregates, not floats."""
    return isinstance(t, (IntT, BoolT, FixedT, EnumT))


def show(t, raw: str) -> str:
    """A traced raw value as BL writes it: fixed point as its number, an enum as its member,
    a bool as true or false."""
    if raw in ("", None) or not _scalar(t):
        return ""
    v = int(raw)
    if isinstance(t, BoolT):
        return "true" if v else "false"
    if isinstance(t, EnumT):
        return t.members[v] if 0 <= v < len(t.members) else f"{v} (no member)"
    if isinstance(t, FixedT):
        return f"{v / (1 << t.fbits):g}"
    return str(v)


def _dur_text(n: ir.Node) -> str:
    from .graph import duration_text
    return duration_text(n)


class Explainer:
    def __init__(self, p: ir.Program, rows: list[dict]):
        self.p, self.rows = p, rows
        self.params = {n: v for n, _t, v, _s in p.params}

    def col(self, tick: int, name: str) -> str:
        row = self.rows[tick]
        if name not in row:
            raise ExplainError(f"the trace has no column `{name}`: was it recorded from this "
                               "program?")
        return row[name]

    def winner(self, tick: int, sink: ir.Sink) -> str:
        return self.col(tick, "d:" + sink.text())

    def delivered(self, tick: int, sink: ir.Sink) -> str:
        """The value the sink's winner delivered that tick, in the port's type; empty when
        nothing arrived or the trace does not hold it (aggregates, floats, an older trace)."""
        return show(sink.ty, self.rows[tick].get("v:" + sink.text(), ""))

    def sent(self, tick: int, out: str, ty) -> str | None:
        """What an output sent that tick (before its nodes): its value, "" for a message whose
        value is not traced, None for no message (or no such column)."""
        raw = self.rows[tick].get("o:" + out)
        if not raw:
            return None
        return show(ty, raw) if _scalar(ty) else ""

    def left(self, tick: int, me: str, osink) -> bool | None:
        """Whether a message left output `me` this tick (sent, and through the output's own
        nodes); None when the trace cannot tell."""
        if osink is not None and osink.nodes:
            return bool(self.winner(tick, osink))
        if ("o:" + me) not in self.rows[tick]:
            return None
        return bool(self.rows[tick]["o:" + me])

    def window(self, tick: int, sink: ir.Sink, n: ir.Node) -> int | None:
        """Ticks node n's window still covers, this one counted (0: closed); None when the
        trace has no window columns."""
        v = self.rows[tick].get(f"w:{n.id}:{n.kind} {sink.text()} by {n.control.text()}")
        return None if v in (None, "") else int(v)

    def value_of(self, tick: int, src_text: str) -> str:
        """A sensor's reading that tick, when the trace holds it."""
        key = "s:" + src_text
        row = self.rows[tick]
        if key in row:
            return row[key]
        sub = [k for k in row if k.startswith(key + "[") or k.startswith(key + ".")]
        if sub:
            return "[" + ", ".join(row[k] for k in sub) + "]"
        return ""

    def nodes(self, tick: int, sink: ir.Sink, won: str) -> list[str]:
        """What each S/I node on the sink did this tick, as far as the trace shows."""
        out = []
        for n in sink.nodes:
            head = (f"{n.kind} by {n.control.text()} for {_dur_text(n)}"
                    f"{' delayed' if n.delayed else ''} (node {n.id}, line {n.span.line})")
            tag = f"{n.kind} by {n.control.text()}"
            d = const_ticks(n.ticks, self.params)
            if n.control.kind == "sensor":
                out.append(f"{head}: its controller is a sensor, so its window is always open")
                continue
            if won == tag:
                out.append(f"{head}: the controller's message took the place of the stream")
                continue
            w = self.window(tick, sink, n)
            verb = ("discarded the stream" if n.kind == "inhibit" else
                    "let only the controller's messages through")
            if w is not None:
                if w == 0:
                    out.append(f"{head}: window closed")
                    continue
                k = self.opened(tick, sink, n)
                at = f"opened at tick {k}, " if k is not None else ""
                out.append(f"{head}: window open ({at}open through {tick + w - 1}); it {verb}")
                continue
            last = None
            for k in range(tick - 1, -1, -1):
                if self.winner(k, sink) == tag:
                    last = k
                    break
                if d is not None and tick - k >= d:
                    break
            if last is not None and d is not None and tick - last < d:
                out.append(f"{head}: window open (opened at tick {last}, open through "
                           f"{last + d - 1}); it {verb}")
            elif n.kind == "inhibit" and not won:
                out.append(f"{head}: may have inhibited this tick (the trace does not record "
                           "inhibition windows)")
            else:
                out.append(f"{head}: no sign of an open window")
        return out

    def opened(self, tick: int, sink: ir.Sink, n: ir.Node) -> int | None:
        """The tick node n's open window began: the first of the run of open ticks up to this
        one, or the last tick in it the controller's message reached the node (which restarts
        the window)."""
        k = tick
        while k > 0 and (self.window(k - 1, sink, n) or 0) > 0:
            k -= 1
        ctl = n.control.text()
        if n.control.kind != "sensor" and ("o:" + ctl) in self.rows[tick]:
            lag = 1 if n.delayed else 0
            for j in range(tick, k - 1, -1):
                if j - lag >= 0 and self.rows[j - lag].get("o:" + ctl):
                    return j
        return k

    def state(self, tick: int, inst: str) -> str | None:
        key = "state:" + inst
        if key not in self.rows[tick]:
            return None
        st = self.rows[tick][key]
        since = tick
        while since > 0 and self.rows[since - 1].get(key) == st:
            since -= 1
        return f"{st} (since tick {since})"

    def explain(self, tick: int, name: str, index) -> str:
        p = self.p
        b = self.behavior(name, index)
        if not 0 <= tick < len(self.rows):
            raise ExplainError(f"tick {tick} is outside the trace (ticks 0..{len(self.rows) - 1})")
        inst = name + ("" if index is None else f"[{index}]")
        L = [f"tick {tick} ({tick / p.hz:.2f} s), {inst}"
             + (f" in module {b.module}" if b.module else "")]
        st = self.state(tick, inst)
        if st:
            L.append(f"  state: {st}")
        L.append("  inputs:")
        for port in b.inputs:
            sink = p.in_sinks[(name, index, port.name)]
            won = self.winner(tick, sink)
            L.append(f"    {port.name}: {port.ty}")
            if not sink.inbound and not sink.nodes:
                L.append("      not wired: keeps its initial value")
                continue
            if won:
                who = won if won.startswith(("suppress", "inhibit")) else self._src(won, tick)
                val = self.delivered(tick, sink)
                L.append(f"      got {val} from {who}" if val else
                         f"      got a message from {who}" + ("" if _scalar(sink.ty) else
                                                          " (an aggregate: its value is not "
                                                          "traced)"))
            else:
                L.append("      nothing arrived: the port kept its value and is not fresh")
            for x in sink.inbound:
                mark = "won" if won == x.src.text() else "   "
                L.append(f"      {mark} {x.src.text()} @{x.priority}{' delayed' if x.delayed else ''}")
            for line in self.nodes(tick, sink, won):
                L.append(f"      node: {line}")
        outs = []
        for port in b.outputs:
            me = f"{inst}.{port.name}"
            osink = p.out_sinks.get((name, index, port.name))
            lines = []
            if ("o:" + me) in self.rows[tick]:
                v = self.sent(tick, me, port.ty)
                lines.append("      sent nothing" if v is None else
                             f"      sent {v}" if v else "      sent a message")
            said = self.sent(tick, me, port.ty) is not None
            if osink is not None and osink.nodes:
                w = self.winner(tick, osink)
                lines.append("      sent, and passed its own nodes" if w == "self" else
                             f"      on the output: {w}" if w else
                             "      nothing left the output (inhibited)" if said else
                             "      nothing left the output (not sent, or inhibited)")
                for line in self.nodes(tick, osink, w):
                    lines.append(f"      node: {line}")
            left = self.left(tick, me, osink)
            for s in list(p.in_sinks.values()) + p.act_sinks + p.mod_sinks:
                wires = [x for x in s.inbound if x.src.text() == me]
                if not wires:
                    continue
                w = self.winner(tick, s) if s.kind != "module" else ""
                x = wires[0]
                if s.kind == "module":
                    lines.append(f"      -> {s.text()} (activation is not traced)")
                    continue
                if w == me:
                    v = self.delivered(tick, s)
                    what = "delivered (won)" + (f": {v}" if v and s.kind != "actuator" else "")
                elif left is False:
                    what = ("its message did not leave the output" if said else
                            "it sent nothing") + ("" if w else "; nothing arrived there")
                elif not w:
                    what = "nothing arrived there"
                elif w.startswith(("suppress", "inhibit")):
                    what = f"suppressed: {w} took its place"
                else:
                    win = next((y for y in s.inbound if y.src.text() == w), None)
                    maybe = " (or sent nothing)" if left is None else ""
                    if win is not None and win.priority == x.priority and s.resolve:
                        what = (f"combined by resolve {s.resolve} at @{x.priority}"
                                + (" (or sent nothing; " if left is None else " (")
                                + f"the first sender was {w})")
                    else:
                        what = f"lost to {w}" + (f" @{win.priority}" if win else "") + maybe
                val = ""
                if s.kind == "actuator":
                    key = "a:" + s.text()
                    if key in self.rows[tick]:
                        val = f"; {s.text()} = {self.rows[tick][key]}"
                lines.append(f"      -> {s.text()} @{x.priority}"
                             f"{' delayed' if x.delayed else ''}: {what}{val}")
                for line in self.nodes(tick, s, w):
                    lines.append(f"         node: {line}")
            for s in self.all_sinks():
                for n in s.nodes:
                    if n.control.text() != me:
                        continue
                    w = self.winner(tick, s)
                    tag = f"{n.kind} by {me}"
                    win = self.window(tick, s, n)
                    did = ("its message took the place of the stream" if w == tag else
                           "no message of it reached the node's target this tick")
                    if n.kind == "inhibit":
                        did = "a trigger only (inhibition windows are not traced)"
                    if win is not None and w != tag:
                        did = (f"window open through tick {tick + win - 1}" if win else
                               "window closed")
                    lines.append(f"      controls {n.kind} node {n.id} on {s.text()} for "
                                 f"{_dur_text(n)}: {did}")
            outs.append((port, lines))
        return "\n".join(L + _outputs_block(outs)) + "\n"

    def over(self, first: int, last: int, name: str, index, limit: int) -> str:
        """Over ticks first..last: for each input of the instance, who won how many ticks with
        which values, the ticks the winner changed, and each node's open windows; for each output,
        what it sent and how often each destination took it."""
        p = self.p
        b = self.behavior(name, index)
        if not (0 <= first <= last < len(self.rows)):
            raise ExplainError(f"ticks {first}..{last} are not in the trace (ticks 0.."
                               f"{len(self.rows) - 1})")
        inst = name + ("" if index is None else f"[{index}]")
        ticks = range(first, last + 1)
        L = [f"{inst} over ticks {first}..{last} ({len(ticks)} ticks, {first / p.hz:.2f} s .. "
             f"{last / p.hz:.2f} s)" + (f" in module {b.module}" if b.module else "")]
        if ("state:" + inst) in self.rows[first]:
            runs = _runs([self.rows[t]["state:" + inst] for t in ticks], first)
            L.append("  states: " + _listed([f"{v} at {t}" for t, v in runs], limit))
        L.append("  inputs:")
        for port in b.inputs:
            sink = p.in_sinks[(name, index, port.name)]
            L.append(f"    {port.name}: {port.ty}")
            if not sink.inbound and not sink.nodes:
                L.append("      not wired: keeps its initial value")
                continue
            L.extend(self._tally(sink, ticks, limit))
            for n in sink.nodes:
                L.append("      " + self._windows(sink, n, ticks, limit))
        outs = []
        for port in b.outputs:
            me = f"{inst}.{port.name}"
            lines = []
            if ("o:" + me) in self.rows[first]:
                sent = [self.sent(t, me, port.ty) for t in ticks]
                n = sum(v is not None for v in sent)
                vals = [v for v in sent if v]
                lines.append(f"      sent in {n} of {_n(len(ticks))}" +
                             (f", values {_range(vals, port.ty)}" if vals else ""))
            for s in self.all_sinks():
                if s.kind == "module" or not any(x.src.text() == me for x in s.inbound):
                    continue
                x = next(x for x in s.inbound if x.src.text() == me)
                won = sum(self.winner(t, s) == me for t in ticks)
                line = f"      -> {s.text()} @{x.priority}: won {_n(won)}"
                if s.resolve:
                    # it left, a wire of its priority was first: its message went into the
                    # resolve (only the first sender is traced)
                    osink = p.out_sinks.get((name, index, port.name))
                    same = {y.src.text() for y in s.inbound if y.priority == x.priority} - {me}
                    comb = sum(bool(self.left(t, me, osink)) and self.winner(t, s) in same
                               for t in ticks)
                    line += f", combined by resolve {s.resolve} in {_n(comb)}"
                lines.append(line)
            for s in self.all_sinks():
                for n in s.nodes:
                    if n.control.text() == me:
                        lines.append(f"      controls {n.kind} node {n.id} on {s.text()}: "
                                     + self._windows(s, n, ticks, limit).split(": ", 1)[1])
            outs.append((port, lines))
        return "\n".join(L + _outputs_block(outs)) + "\n"

    def _tally(self, sink: ir.Sink, ticks, limit: int) -> list[str]:
        won = [self.winner(t, sink) for t in ticks]
        vals = [self.delivered(t, sink) for t in ticks]
        L = []
        whos = [x.src.text() for x in sink.inbound] + [f"{n.kind} by {n.control.text()}"
                                                       for n in sink.nodes if n.kind == "suppress"]
        for who in whos + sorted(set(won) - set(whos) - {""}):
            vs = [v for w, v in zip(won, vals) if w == who and v]
            k = won.count(who)
            pri = next((f" @{x.priority}" for x in sink.inbound if x.src.text() == who), "")
            line = f"      {who}{pri}: won {_n(k)}" + (f", values {_range(vs, sink.ty)}"
                                                    if vs else "")
            x = next((x for x in sink.inbound if x.src.text() == who), None)
            if sink.resolve and x is not None and "." in who:
                # a sender of the winner's priority whose message left: combined by the resolve
                same = {y.src.text() for y in sink.inbound if y.priority == x.priority} - {who}
                osink = next((o for o in self.p.out_sinks.values() if o.text() == who), None)
                comb = sum(w in same and bool(self.left(t, who, osink))
                           for t, w in zip(ticks, won))
                if comb:
                    line += f", combined by resolve {sink.resolve} in {_n(comb)}"
            L.append(line)
        if "" in won:
            L.append(f"      nothing arrived: {_n(won.count(''))}")
        changes = []
        for t, (w, v) in zip(ticks, zip(won, vals)):
            if t == ticks[0] or w != won[t - ticks[0] - 1]:
                changes.append(f"{t} {w or 'nothing'}" + (f" ({v})" if v else ""))
        L.append("      winner from tick: " + _listed(changes, limit))
        return L

    def _windows(self, sink: ir.Sink, n: ir.Node, ticks, limit: int) -> str:
        head = f"node {n.id} {n.kind} by {n.control.text()} for {_dur_text(n)}"
        if self.window(ticks[0], sink, n) is None:
            return f"{head}: the trace has no window columns"
        open_ = [t for t in ticks if (self.window(t, sink, n) or 0) > 0]
        spans, start = [], None
        for t in ticks:
            on = (self.window(t, sink, n) or 0) > 0
            if on and start is None:
                start = t
            if not on and start is not None:
                spans.append(f"{start}..{t - 1}")
                start = None
        if start is not None:
            spans.append(f"{start}..{ticks[-1]}")
        return (f"{head}: open {len(open_)} of {_n(len(ticks))}"
                + (": " + _listed(spans, limit) if spans else ""))

    def behavior(self, name: str, index):
        p = self.p
        b = next((x for x in p.behaviors if x.name == name), None)
        if b is None:
            from .diagnostics import nearest
            near = nearest(name, [x.name for x in p.behaviors])
            raise ExplainError(f"no behavior `{name}` in {p.name}"
                               + (f"; did you mean `{near}`?" if near else "")
                               + "; its instances: " + instances(p))
        if b.replicated and (index is None or not 0 <= index < b.count):
            raise ExplainError(f"`{name}` has {b.count} instances: name one, `{name}[0]` .. "
                               f"`{name}[{b.count - 1}]`")
        if not b.replicated and index is not None:
            raise ExplainError(f"`{name}` is not replicated: write `{name}`")
        return b

    def all_sinks(self) -> list:
        p = self.p
        return list(p.in_sinks.values()) + list(p.out_sinks.values()) + p.act_sinks

    def _src(self, text: str, tick: int) -> str:
        if "." in text:
            return f"{text} (behavior {text.split('.')[0]})"
        return f"sensor {text}"


def _n(k: int) -> str:
    return f"{k} tick" + ("" if k == 1 else "s")


def _runs(values: list, first: int) -> list:
    """(tick, value) where the value changes, the first tick included."""
    return [(first + k, v) for k, v in enumerate(values) if k == 0 or v != values[k - 1]]


def _listed(items: list[str], limit: int) -> str:
    if len(items) <= limit:
        return ", ".join(items)
    return ", ".join(items[:limit]) + f", ... ({len(items) - limit} more; --limit N shows more)"


def _range(vals: list[str], t) -> str:
    """The values a port carried: all of them when few, else the least and the greatest."""
    distinct = list(dict.fromkeys(vals))
    if len(distinct) <= 4:
        return ", ".join(distinct)
    if isinstance(t, (IntT, FixedT)):
        nums = sorted(distinct, key=float)
        return f"{nums[0]} .. {nums[-1]} ({len(distinct)} distinct)"
    return ", ".join(distinct[:4]) + ", ..."


def instances(p: ir.Program) -> str:
    """Every instance `--instance` may name, replicated ones as a range: `Land[0..5]`."""
    return ", ".join(f"{b.name}[0..{b.count - 1}]" if b.replicated else b.name
                     for b in p.behaviors)


def parse_instance(text: str):
    m = re.fullmatch(r"\s*([A-Za-z_][A-Za-z0-9_]*)\s*(?:\[\s*(\d+)\s*\])?\s*", text)
    if not m:
        raise ExplainError(f"`{text}` is not an instance name (write `Leg[3]` or `Sink`)")
    return m.group(1), None if m.group(2) is None else int(m.group(2))


def tick_range(text: str | None, n: int) -> tuple[int, int]:
    if not n:
        raise ExplainError("the trace has no ticks")
    if text is None:
        return 0, n - 1
    m = re.fullmatch(r"\s*(\d*)\s*:\s*(\d*)\s*", text)
    if not m:
        raise ExplainError(f"--ticks `{text}` is not A:B (`100:200`, `:50`, `1200:`)")
    return (int(m.group(1)) if m.group(1) else 0,
            int(m.group(2)) if m.group(2) else n - 1)


def _args(argv):
    ap = argparse.ArgumentParser(prog="blc explain", description="Why an instance got what it "
                                 "got in one tick, or who won its ports over a run, from a trace "
                                 "(python -m sim_harness --trace).")
    ap.add_argument("input", help="the root .bl file the run used")
    ap.add_argument("--trace", required=True, help="trace.csv of the run")
    ap.add_argument("--tick", type=int, help="one tick in detail (without it: the whole trace, "
                    "or --ticks, in summary)")
    ap.add_argument("--ticks", metavar="A:B", help="the summary over ticks A..B (either end may "
                    "be left out)")
    ap.add_argument("--limit", type=int, default=20, metavar="N",
                    help="at most N winner changes and windows a line in the summary (20)")
    ap.add_argument("--instance", required=True, help="a behavior instance: `Leg[3]`, `Sink`")
    ap.add_argument("-I", dest="include", action="append", default=[], metavar="DIR")
    ap.add_argument("--debug", action="store_true")
    return ap.parse_args(argv)


def main(argv) -> int:
    from .driver import compile_ir
    args = _args(argv)
    prog, rep = compile_ir(args.input, args.include)
    if rep.diags:
        print(rep.render(), file=sys.stderr)
    if prog is None:
        return 1
    try:
        with open(args.trace, newline="") as f:
            rows = list(csv.DictReader(f))
    except OSError as e:
        print(f"blc explain: error: cannot read `{args.trace}`: {e.strerror or e}",
              file=sys.stderr)
        return 1
    try:
        name, index = parse_instance(args.instance)
        ex = Explainer(prog, rows)
        if args.tick is not None:
            if args.ticks is not None:
                raise ExplainError("give --tick (one tick) or --ticks (a summary), not both")
            sys.stdout.write(ex.explain(args.tick, name, index))
        else:
            first, last = tick_range(args.ticks, len(rows))
            sys.stdout.write(ex.over(first, last, name, index, max(1, args.limit)))
    except ExplainError as e:
        print(f"blc explain: error: {e}", file=sys.stderr)
        return 1
    return 0


def _outputs_block(outs) -> list[str]:
    """The outputs section of a behavior's explanation: each port with its lines, or "not wired"."""
    if not outs:
        return []
    L = ["  outputs:"]
    for port, lines in outs:
        L.append(f"    {port.name}: {port.ty}")
        L.extend(lines or ["      not wired"])
    return L
