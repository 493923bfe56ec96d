"""`blc graph`: the program's network as a Graphviz diagram, in the style of Brooks' figures."""
from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys

from . import ir

FONT = "Helvetica"
COLOR = {"suppress": "#1f5fa8", "inhibit": "#b22222"}


def _q(s: str) -> str:
    return '"' + s.replace("\\", "\\\\").replace('"', '\\"') + '"'


def _h(s: str) -> str:
    """Text for an HTML-like label."""
    return s.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")


def _inst(name: str, index) -> str:
    return name if index is None else f"{name}[{index}]"


def duration_text(node: ir.Node) -> str:
    """The window length as the source wrote it (`win ticks`, `30 ms`)."""
    span = node.span
    text = span.file.text[span.start:span.end]
    m = re.search(r"\bfor\s+(.*?)\s*(?:\bdelayed\s*)?;?\s*$", text, re.S)
    return " ".join(m.group(1).split()) if m else "?"


def _prio_text(prios: list[int]) -> str:
    ps = sorted(set(prios))
    if len(ps) == 1:
        return f"@{ps[0]}"
    if ps == list(range(ps[0], ps[-1] + 1)):
        return f"@{ps[0]}..{ps[-1]}"
    return "@{" + ",".join(map(str, ps)) + "}"


class Graph:
    """Builds the DOT text; `fold` draws a replicated behavior once, with its count."""

    def __init__(self, p: ir.Program, fold: bool = True, keep=None, legend: bool = False,
                 focus=None):
        self.p, self.fold = p, fold
        self.keep = keep             # behavior names to draw (None: all); others as context
        self.focus = focus           # (distances from the focus, depth) for --focus
        if focus is not None:
            self.keep = {k[1] for k in focus[0] if k[0] == "b"}
        self.legend = legend
        self.behs = {b.name: b for b in p.behaviors}
        self.edges: dict = {}        # key -> {"prios": [...], "count": n, attrs...}
        self.snodes: dict = {}       # folded node key -> {"id", "kind", "dur", "count", ...}
        self.elem_ports: dict = {}   # ("s"|"a", name) -> sorted element indices drawn as ports
        self.beh_names: dict = {}    # drawn node id -> behavior name

    # -- names of drawn things -----------------------------------------------------------
    def beh_id(self, name: str, index) -> str:
        nid = f"b_{name}" if self.fold or index is None else f"b_{name}_{index}"
        self.beh_names[nid] = name
        return nid

    def src_end(self, src: ir.Source) -> str:
        """Where a wire carrying src's messages starts: a port, or the last node on an output."""
        if src.kind == "sensor":
            if src.index is not None and not self.fold:
                self.elem_ports.setdefault(("s", src.name), set()).add(src.index)
                return f"{_q('s_' + src.name)}:e{src.index}:e"
            return f"{_q('s_' + src.name)}:w:e"
        out = self.p.out_sinks.get((src.name, src.index, src.port))
        if out is not None and out.nodes:
            return _q(self.chain(out)[-1])
        return f"{_q(self.beh_id(src.name, src.index))}:o_{src.port}:e"

    def sink_end(self, s: ir.Sink) -> str:
        """The port a sink's stream arrives at (after its nodes)."""
        if s.kind == "in":
            return f"{_q(self.beh_id(s.name, s.index))}:i_{s.port}:w"
        if s.kind == "module":
            return _q(f"m_{s.name}_active")
        if s.index is not None and not self.fold:
            self.elem_ports.setdefault(("a", s.name), set()).add(s.index)
            return f"{_q('a_' + s.name)}:e{s.index}:w"
        return f"{_q('a_' + s.name)}:w:w"

    def fold_key(self, s: ir.Sink | ir.Source):
        idx = None if self.fold else s.index
        return (s.kind, s.name, idx, s.port)

    def chain(self, s: ir.Sink) -> list[str]:
        """The S/I node ids on a sink, in declaration order (the stream flows through them)."""
        sig = tuple((n.kind, self.fold_key(n.control), duration_text(n), n.delayed)
                    for n in s.nodes)
        ids = []
        for k, n in enumerate(s.nodes):
            key = (self.fold_key(s), sig, k)

            got = self.snodes.get(key)
            if got is None:
                got = self.snodes[key] = {"id": f"n{n.id}", "node": n, "sink": s, "count": 0,
                                          "pos": k, "chain": sig, "members": set()}
            got["members"].add((s.name, s.index, s.port, n.id))
            ids.append(got["id"])
        return ids

    # -- wires ----------------------------------------------------------------------------
    def edge(self, tail: str, head: str, prio: int | None = None, label: str = "",
             delayed: bool = False, pair=None, **attrs):
        key = (tail, head, label, delayed, tuple(sorted(attrs.items())))
        e = self.edges.get(key)
        if e is None:
            e = self.edges[key] = {"tail": tail, "head": head, "label": label, "prios": [],
                                   "count": 0, "attrs": attrs, "delayed": delayed, "pairs": []}
        e["count"] += 1
        if pair is not None:
            e["pairs"].append(pair)
        if prio is not None:
            e["prios"].append(prio)

    def sink_edges(self, s: ir.Sink):
        if s.kind == "out":
            self.chain(s)   # drawn from the output port through its nodes to every wire
            return
        chain = self.chain(s)
        first = _q(chain[0]) if chain else self.sink_end(s)
        for x in s.inbound:
            pair = (x.src.index, s.index) if x.src.kind == "out" and x.src.name == s.name \
                and s.kind == "in" else None
            self.edge(self.src_end(x.src), first, x.priority, str(s.ty), x.delayed, pair)
        if chain:
            self.chain_edges(chain, self.sink_end(s), s)

    def chain_edges(self, chain: list[str], end: str, s: ir.Sink):
        for a, b in zip(chain, chain[1:] + [None]):
            self.edge(_q(a), _q(b) if b else end, None, "")
        for n in s.nodes:
            nid = self.chain_id(s, n)
            self.edge(self.src_end(n.control), _q(nid), None, "", n.delayed, color=COLOR[n.kind])

    def chain_id(self, s: ir.Sink, n: ir.Node) -> str:
        for info in self.snodes.values():
            if (s.name, s.index, s.port, n.id) in info["members"]:
                return info["id"]
        raise KeyError(n.id)  # pragma: no cover

    def out_chains(self):
        for key in sorted(self.p.out_sinks, key=lambda k: (k[0], k[1] or 0, k[2])):
            s = self.p.out_sinks[key]
            if not s.nodes:
                continue
            chain = self.chain(s)
            port = f"{_q(self.beh_id(s.name, s.index))}:o_{s.port}:e"
            self.edge(port, _q(chain[0]), None, "")
            for a, b in zip(chain, chain[1:]):
                self.edge(_q(a), _q(b), None, "")
            for n in s.nodes:
                self.edge(self.src_end(n.control), _q(self.chain_id(s, n)), None, "", n.delayed,
                          color=COLOR[n.kind])

    # -- the whole picture ----------------------------------------------------------------
    def build(self) -> str:
        p = self.p
        sinks = [p.in_sinks[k] for k in sorted(p.in_sinks, key=lambda k: (k[0], k[1] or 0, k[2]))]
        sinks += p.act_sinks + p.mod_sinks
        for s in sinks:
            self.sink_edges(s)
        self.out_chains()
        context = self.select() if self.keep is not None else set()
        L = [f"digraph {_q(p.name)} {{",
             "  rankdir=LR; newrank=true; compound=true; splines=true;",
             "  nodesep=0.25; ranksep=0.9; pad=0.3;",
             f"  graph [fontname={_q(FONT)}, fontsize=14, labelloc=t, "
             f"label={_q(f'{p.name} at {p.hz} Hz')}];",
             f"  node [fontname={_q(FONT)}, fontsize=12, shape=plain];",
             f"  edge [fontname={_q(FONT)}, fontsize=10, arrowsize=0.7];"]
        for side, rank, items, fill in (("s", "source", p.sensors, "#e8f1fb"),
                                        ("a", "sink", p.actuators, "#fdf0e0")):
            L.append(f"  {{ rank={rank};")
            unused = []
            for n, t, *_rest in items:
                if self.used(side, n):
                    L.append("    " + self.io_node(side, n, t, fill))
                else:   # part of the robot's interface that this program leaves alone
                    unused.append(f"{n}: {t}")
            if unused and self.keep is None:
                what = "sensors" if side == "s" else "actuators"
                L.append(f"    {_q(side + '_unused')} [shape=box, style=\"rounded,dashed\", "
                         "color=\"#bbbbbb\", fontcolor=\"#888888\", fontsize=9, "
                         f"label={_q(f'not wired ({what}):' + chr(10) + chr(10).join(unused))}];")
            L.append("  }")
        by_mod: dict = {}
        for b in p.behaviors:
            if self.keep is None or b.name in self.keep:
                by_mod.setdefault(b.module, []).append(b)
        for b in by_mod.get(None, []):
            L += self.beh_nodes(b, "  ")
        for m in p.modules:
            if m.name not in by_mod and not any(s.name == m.name and self.drawn(
                    _q(f"m_{m.name}_active")) for s in p.mod_sinks):
                continue
            flags = " ".join(f for f, on in (("inactive", not m.active), ("reset", m.reset)) if on)
            L.append(f"  subgraph {_q('cluster_m_' + m.name)} {{")
            L.append(f"    label={_q('module ' + m.name + (' (' + flags + ')' if flags else ''))};"
                     " style=\"rounded,dashed\"; color=\"#777777\"; fontsize=13;")
            if any(s.name == m.name for s in p.mod_sinks) and \
                    self.drawn(_q(f"m_{m.name}_active")):
                L.append(f"    {_q('m_' + m.name + '_active')} [shape=box, style=rounded, "
                         "fontsize=10, label=\"active\", margin=\"0.05,0.02\"];")
            for b in by_mod.get(m.name, []):
                L += self.beh_nodes(b, "    ")
            L.append("  }")
        for name in sorted(context):
            L.append(f"  {_q('x_' + name)} [shape=box, style=\"rounded,dashed\", color=\"#999999\", "
                     f"fontcolor=\"#666666\", fontsize=10, label={_q(name)}];")
        for info in sorted(self.snodes.values(), key=lambda i: int(i["id"][1:])):
            if not self.drawn(_q(info["id"])):
                continue
            n = info["node"]
            letter = "S" if n.kind == "suppress" else "I"
            count = len(info["members"])
            xl = duration_text(n) + (f" ×{count}" if count > 1 else "") + self.subset(info)
            L.append(f"  {_q(info['id'])} [shape=circle, width=0.32, fixedsize=true, "
                     f"label={_q(letter)}, fontsize=11, color={_q(COLOR[n.kind])}, "
                     f"fontcolor={_q(COLOR[n.kind])}, penwidth=1.5, xlabel={_q(xl)}];")
        for e in self.edges.values():
            parts = []
            label = e["label"]
            if e["prios"]:
                label += " " + _prio_text(e["prios"])
            if e["delayed"]:
                label += " delayed"
            ring = _ring(e["pairs"]) if e["tail"].split(":")[0] == e["head"].split(":")[0] \
                else None
            if ring:
                label += " ring " + ring
            elif e["count"] > 1:
                label += f" ×{e['count']}"
            if label.strip():
                parts.append(f"label={_q(label.strip())}")
            for k, v in sorted(e["attrs"].items()):
                parts.append(f"{k}={_q(v)}")
            if e["delayed"]:
                # a delayed wire closes a loop: drawn dashed, and it does not push ranks apart
                parts.append('style="dashed", constraint=false')
            attrs = f" [{', '.join(parts)}]" if parts else ""
            L.append(f"  {e['tail']} -> {e['head']}{attrs};")
        if self.legend:
            L += LEGEND
        L.append("}")
        return "\n".join(L) + "\n"

    # -- a part of the network -------------------------------------------------------------
    def owner(self, end: str):
        """The behavior an end of a drawn edge belongs to (an S/I node: its target's), or
        None for a sensor, an actuator or a module's activation."""
        k = self.end_key(end)
        return k[1] if k[0] == "b" else None

    def end_key(self, end: str):
        """What an end of a drawn edge stands for: ("b", behavior) (an S/I node: its
        target), ("sensor" | "actuator" | "module", name)."""
        nid = end.split(":")[0].strip('"')
        if nid.startswith("b_"):
            return ("b", self.beh_names[nid])
        if nid.startswith("x_"):
            return ("b", nid[2:])
        if nid.startswith("s_"):
            return ("sensor", nid[2:])
        if nid.startswith("a_"):
            return ("actuator", nid[2:])
        if nid.startswith("m_"):
            return ("module", nid[2:-len("_active")])
        for info in self.snodes.values():
            if info["id"] == nid:
                s = info["sink"]
                return ("b" if s.kind in ("in", "out") else s.kind, s.name)
        return ("?", nid)

    def select(self) -> set:
        """Keep the edges that touch a kept behavior; the far end of one that leaves the
        selection is drawn as a small context box. Returns the context names."""
        context, kept = set(), {}
        if self.focus is not None:
            # the edges among what lies within the depth, save those between two things
            # at the edge of it (they would pull in what lies beyond)
            dist, depth = self.focus
            for key, e in self.edges.items():
                a, b = self.end_key(e["tail"]), self.end_key(e["head"])
                if a in dist and b in dist and min(dist[a], dist[b]) < depth:
                    kept[key] = e
            self.edges = kept
            return context
        kept_mods = {b.module for b in self.p.behaviors if b.name in self.keep}
        for key, e in self.edges.items():
            a, b = self.owner(e["tail"]), self.owner(e["head"])
            k = self.end_key(e["head"])
            if k[0] == "module" and k[1] in kept_mods:   # the module's own activation
                b = next(x.name for x in self.p.behaviors if x.module == k[1])
                e = dict(e)
            if a not in self.keep and b not in self.keep:
                # an edge between a sensor or actuator and an S/I node of a kept target
                if not (a is None and b is None and self.io_edge_kept(e)):
                    continue
            for side, who in (("tail", a), ("head", b)):
                if who is not None and who not in self.keep and \
                        self.end_key(e[side])[0] == "b":
                    context.add(who)
                    e = dict(e, **{side: _q("x_" + who)})
            kept[key] = e
        self.edges = kept
        return context

    def io_edge_kept(self, e) -> bool:
        return any(self.owner(x["head"]) in self.keep for x in self.edges.values()
                   if x["tail"] == e["head"])

    def drawn(self, node: str) -> bool:
        pre = node + ":"
        return self.keep is None or any(
            x == node or x.startswith(pre) for e in self.edges.values()
            for x in (e["tail"], e["head"]))

    def subset(self, info) -> str:
        """` on [1]` when a folded node sits on only some instances of a replicated behavior."""
        s = info["sink"]
        b = self.behs.get(s.name) if s.kind in ("in", "out") else None
        if not self.fold or b is None or not b.replicated:
            return ""
        idx = sorted({m[1] for m in info["members"]})
        return "" if len(idx) == b.count else " on [" + ",".join(map(str, idx)) + "]"

    def used(self, side: str, name: str) -> bool:
        pre = _q(side + "_" + name) + ":"
        return any(e["tail"].startswith(pre) or e["head"].startswith(pre)
                   for e in self.edges.values())

    def io_node(self, side: str, name: str, ty, fill: str) -> str:
        rows = [f'<TR><TD PORT="w" BGCOLOR="{fill}"><B>{_h(name)}</B>: {_h(str(ty))}</TD></TR>']
        for k in sorted(self.elem_ports.get((side, name), ())):
            rows.append(f'<TR><TD PORT="e{k}">[{k}]</TD></TR>')
        tab = ('<TABLE BORDER="0" CELLBORDER="1" CELLSPACING="0" CELLPADDING="4" STYLE="ROUNDED">'
               + "".join(rows) + "</TABLE>")
        return f"{_q(side + '_' + name)} [label=<{tab}>];"

    def beh_nodes(self, b: ir.Behavior, ind: str) -> list[str]:
        if not b.replicated:
            return [ind + self.beh_node(b, None)]
        if self.fold:
            return [ind + self.beh_node(b, None)]
        L = [f"{ind}subgraph {_q('cluster_b_' + b.name)} {{",
             f"{ind}  label={_q(f'{b.name}[{b.count}]')}; style=dotted; color=\"#999999\";"]
        for i in range(b.count):
            L.append(ind + "  " + self.beh_node(b, i))
        L.append(ind + "}")
        return L

    def beh_node(self, b: ir.Behavior, index) -> str:
        if b.replicated and index is None:
            title = f"<B>{_h(b.name)}</B> ×{b.count}"
        else:
            title = f"<B>{_h(_inst(b.name, index))}</B>"
        extra = []
        if b.machine:
            extra.append(f"machine: {len(b.machine.states)} states")
        if b.timers:
            extra.append("timers: " + ", ".join(b.timers))
        rows = [f'<TR><TD COLSPAN="2" BGCOLOR="#f2f2f2">{title}</TD></TR>']
        for k in range(max(len(b.inputs), len(b.outputs))):
            cells = []
            if k < len(b.inputs):
                x = b.inputs[k]
                cells.append(f'<TD PORT="i_{x.name}" ALIGN="LEFT">{_h(x.name)}</TD>')
            else:
                cells.append("<TD BORDER=\"0\"></TD>")
            if k < len(b.outputs):
                x = b.outputs[k]
                cells.append(f'<TD PORT="o_{x.name}" ALIGN="RIGHT">{_h(x.name)}</TD>')
            else:
                cells.append("<TD BORDER=\"0\"></TD>")
            rows.append("<TR>" + "".join(cells) + "</TR>")
        if extra:
            rows.append(f'<TR><TD COLSPAN="2" BORDER="0"><FONT POINT-SIZE="9">'
                        f'{_h("; ".join(extra))}</FONT></TD></TR>')
        border = "2" if b.replicated and index is None else "1"
        tab = (f'<TABLE BORDER="{border}" CELLBORDER="1" CELLSPACING="0" CELLPADDING="4">'
               + "".join(rows) + "</TABLE>")
        return f"{_q(self.beh_id(b.name, index))} [label=<{tab}>];"


def _ring(pairs) -> str | None:
    """`0→1→2→5→4→3→0` when the wires of a folded behavior to itself pass each instance to
    exactly one other, round one cycle through all of them."""
    nxt = dict(pairs)
    if len(pairs) < 2 or len(nxt) != len(pairs) or sorted(nxt) != sorted(nxt.values()):
        return None
    start = min(nxt)
    cyc, cur = [start], nxt[start]
    while cur != start and len(cyc) <= len(nxt):
        cyc.append(cur)
        cur = nxt[cur]
    if len(cyc) != len(nxt):
        return None
    return "→".join(map(str, cyc + [start]))


# What the drawing's marks mean: one HTML table, in a corner of its own.
LEGEND = [
    '  subgraph "cluster_legend" { label="legend"; fontsize=11; style="rounded"; '
    'color="#cccccc";',
    '    "legend" [shape=plain, fontsize=9, label=<<TABLE BORDER="0" CELLSPACING="2" '
    'CELLPADDING="2">'
    '<TR><TD BORDER="1"><B>B</B> ×6</TD><TD ALIGN="LEFT">a behavior (×N: replicated, drawn '
    'once)</TD></TR>'
    '<TR><TD BORDER="1" BGCOLOR="#e8f1fb">s: T</TD><TD ALIGN="LEFT">a sensor (left); '
    'actuators on the right</TD></TR>'
    '<TR><TD><FONT COLOR="#1f5fa8"><B>(S)</B></FONT></TD><TD ALIGN="LEFT">suppression: the '
    'blue wire\'s messages replace the stream for its window</TD></TR>'
    '<TR><TD><FONT COLOR="#b22222"><B>(I)</B></FONT></TD><TD ALIGN="LEFT">inhibition: the '
    'red wire silences the stream for its window</TD></TR>'
    '<TR><TD>—— T @p</TD><TD ALIGN="LEFT">a wire carrying T at priority p (×n: n wires '
    'folded)</TD></TR>'
    '<TR><TD>- - - delayed</TD><TD ALIGN="LEFT">a delayed wire (next tick); '
    '<I>ring a→b→...</I>: instance a feeds b</TD></TR>'
    '<TR><TD BORDER="1" STYLE="DASHED"><FONT COLOR="#666666">B</FONT></TD>'
    '<TD ALIGN="LEFT">outside the part drawn (--module, --focus)</TD></TR>'
    '</TABLE>>];',
    "  }",
]


def neighbourhood(p: ir.Program, name: str, depth: int) -> dict:
    """What lies within depth wires of `name` (a behavior, sensor or actuator), either way
    along wires and S/I nodes' controls: {("b"|"sensor"|"actuator"|"module", name): wires}."""
    adj: dict = {}

    def link(a, b):
        adj.setdefault(a, set()).add(b)
        adj.setdefault(b, set()).add(a)

    def end(x):
        return ("b", x.name) if x.kind in ("in", "out") else (x.kind, x.name)
    for s in list(p.in_sinks.values()) + list(p.out_sinks.values()) + p.act_sinks + p.mod_sinks:
        for x in s.inbound:
            link(end(x.src), end(s))
        for n in s.nodes:
            link(end(n.control), end(s))
    start = [k for k in adj if k[1] == name and k[0] in ("b", "sensor", "actuator")]
    dist = {k: 0 for k in start}
    frontier = set(start)
    for d in range(1, depth + 1):
        frontier = {m for k in frontier for m in adj.get(k, ())} - set(dist)
        dist.update({k: d for k in frontier})
    return dist


def overview_dot(p: ir.Program, legend: bool = False) -> str:
    """The whole program at a glance: each module one box listing its behaviors, the
    behaviors of no module, sensors and actuators; the wires between two of them drawn as
    one arrow with their count (suppression and inhibition in their colours). The count is of
    the network's wires, one an instance: `wire Step[i].up -> Land[i].up` over six legs is 6,
    as the folded picture's ×6 on the same wire."""
    g = Graph(p)
    sinks = [p.in_sinks[k] for k in sorted(p.in_sinks, key=lambda k: (k[0], k[1] or 0, k[2]))]
    for s in sinks + p.act_sinks + p.mod_sinks:
        g.sink_edges(s)
    g.out_chains()
    mod_of = {b.name: b.module for b in p.behaviors}
    node_of = {}     # S/I node id -> its kind, for the colour of the arrows through it
    on_output = set()    # the ids of nodes on an output: the wires leave from the last one

    for info in g.snodes.values():
        node_of[info["id"]] = info["node"].kind
        if info["sink"].kind == "out":
            on_output.add(info["id"])

    def group(end: str):
        k = g.end_key(end)
        if k[0] == "b" and mod_of.get(k[1]):
            return "g_" + mod_of[k[1]]
        if k[0] == "module":
            return "g_" + k[1]
        return {"b": "b_", "sensor": "s_", "actuator": "a_"}.get(k[0], "?_") + k[1]

    arrows: dict = {}
    for e in g.edges.values():
        head_id = e["head"].split(":")[0].strip('"')
        if head_id in node_of and e["attrs"].get("color"):
            kind = node_of[head_id]           # a control wire into an S/I node
        elif e["tail"].split(":")[0].strip('"') in node_of.keys() - on_output:
            continue                          # the stream out of a node: drawn by its input
        else:
            kind = "wire"
        a, b = group(e["tail"]), group(e["head"])
        if a == b:
            continue
        key = (a, b, kind, e["delayed"])
        arrows[key] = arrows.get(key, 0) + e["count"]
    L = [f"digraph {_q(p.name)} {{",
         "  rankdir=LR; newrank=true; splines=true; nodesep=0.3; ranksep=1.1; pad=0.3;",
         f"  graph [fontname={_q(FONT)}, fontsize=14, labelloc=t, "
         f"label={_q(f'{p.name} at {p.hz} Hz: modules and the wires between them')}];",
         f"  node [fontname={_q(FONT)}, fontsize=12, shape=plain];",
         f"  edge [fontname={_q(FONT)}, fontsize=10, arrowsize=0.7];"]
    used = {x for k in arrows for x in k[:2]}
    for side, rank, items, fill in (("s", "source", p.sensors, "#e8f1fb"),
                                    ("a", "sink", p.actuators, "#fdf0e0")):
        L.append(f"  {{ rank={rank};")
        for n, t, *_rest in items:
            if f"{side}_{n}" in used:
                L.append(f"    {_q(side + '_' + n)} [shape=box, style=\"rounded,filled\", "
                         f"fillcolor={_q(fill)}, label={_q(f'{n}: {t}')}];")
        L.append("  }")
    for b in p.behaviors:
        if b.module is None and f"b_{b.name}" in used:
            title = b.name + (f" ×{b.count}" if b.replicated else "")
            L.append(f"  {_q('b_' + b.name)} [shape=box, label={_q(title)}];")
    for m in p.modules:
        behs = [b.name + (f" ×{b.count}" if b.replicated else "")
                for b in p.behaviors if b.module == m.name]
        flags = " ".join(f for f, on in (("inactive", not m.active), ("reset", m.reset)) if on)
        rows = "".join(f'<TR><TD ALIGN="LEFT">{_h(x)}</TD></TR>' for x in behs)
        tab = (f'<TABLE BORDER="1" CELLBORDER="0" CELLSPACING="0" CELLPADDING="3" '
               f'STYLE="ROUNDED"><TR><TD BGCOLOR="#f2f2f2"><B>module {_h(m.name)}</B>'
               f'{" (" + flags + ")" if flags else ""}</TD></TR>{rows}</TABLE>')
        L.append(f"  {_q('g_' + m.name)} [label=<{tab}>];")
    for (a, b, kind, delayed), n in sorted(arrows.items()):
        label = {"wire": "", "suppress": "S", "inhibit": "I"}[kind]
        label = (label + " " if label else "") + (f"×{n}" if n > 1 else "")
        parts = [f"label={_q(label.strip())}"] if label.strip() else []
        if kind != "wire":
            parts.append(f"color={_q(COLOR[kind])}, fontcolor={_q(COLOR[kind])}")
        if delayed:
            parts.append('style="dashed", constraint=false')
        L.append(f"  {_q(a)} -> {_q(b)}" + (f" [{', '.join(parts)}]" if parts else "") + ";")
    if legend:
        L += LEGEND
    L.append("}")
    return "\n".join(L) + "\n"


def to_dot(p: ir.Program, unfold: bool = False, keep=None, legend: bool = False,
           focus=None) -> str:
    return Graph(p, fold=not unfold, keep=keep, legend=legend, focus=focus).build()


def _args(argv):
    ap = argparse.ArgumentParser(prog="blc graph",
                                 description="Draw a program's network (Graphviz).")
    ap.add_argument("input", help="the root .bl file")
    ap.add_argument("-o", "--output", help="P.svg, P.png or P.dot (default: DOT on standard output)")
    ap.add_argument("-I", dest="include", action="append", default=[], metavar="DIR")
    ap.add_argument("--unfold", action="store_true",
                    help="draw every instance of a replicated behavior")
    ap.add_argument("--module", metavar="M", help="draw only module M's behaviors (and, as "
                    "small boxes, what they are wired to)")
    ap.add_argument("--focus", metavar="NAME", help="draw only what is within --depth wires of "
                    "behavior (or sensor, actuator) NAME, what feeds it and what it feeds")
    ap.add_argument("--depth", type=int, default=1, metavar="N", help="for --focus (default 1)")
    ap.add_argument("--overview", action="store_true", help="each module as one box, with "
                    "the wires between modules, behaviors, sensors and actuators counted")
    ap.add_argument("--no-legend", dest="legend", action="store_false",
                    help="leave out the legend of a rendered picture")
    ap.add_argument("--debug", action="store_true")
    return ap.parse_args(argv)


def main(argv) -> int:
    from .driver import compile_ir
    args = _args(argv)
    fmt = None
    if args.output:
        fmt = os.path.splitext(args.output)[1].lower().lstrip(".")
        if fmt not in ("svg", "png", "dot", "gv", "pdf"):
            print(f"blc graph: error: cannot tell the format of `{args.output}` "
                  "(use .svg, .png, .pdf or .dot)", file=sys.stderr)
            return 1
    dot_exe = None
    if fmt not in (None, "dot", "gv"):
        dot_exe = shutil.which("dot")
        if dot_exe is None:
            print("blc graph: error: Graphviz `dot` is not installed (apt install graphviz), "
                  "so no ." + fmt + " can be drawn; `-o P.dot` writes the DOT text",
                  file=sys.stderr)
            return 1
    prog, rep = compile_ir(args.input, args.include)
    if rep.diags:
        print(rep.render(), file=sys.stderr)
    if prog is None:
        return 1
    keep = None
    if args.module is not None:
        mods = [m.name for m in prog.modules]
        if args.module not in mods:
            print(f"blc graph: error: no module `{args.module}`; the modules are "
                  f"{', '.join(mods) or '(none)'}", file=sys.stderr)
            return 1
        keep = {b.name for b in prog.behaviors if b.module == args.module}
    if args.focus is not None:
        names = [b.name for b in prog.behaviors] + [x[0] for x in prog.sensors + prog.actuators]
        if args.focus not in names:
            from .diagnostics import nearest
            near = nearest(args.focus, names)
            print(f"blc graph: error: no behavior, sensor or actuator `{args.focus}`"
                  + (f"; did you mean `{near}`?" if near else ""), file=sys.stderr)
            return 1
        if args.depth < 0:
            print("blc graph: error: --depth is 0 or more", file=sys.stderr)
            return 1
        if keep is not None:
            print("blc graph: error: give --module or --focus, not both", file=sys.stderr)
            return 1
        focus = (neighbourhood(prog, args.focus, args.depth), args.depth)
    else:
        focus = None
    legend = args.legend and fmt not in (None, "dot", "gv")
    if args.overview:
        text = overview_dot(prog, legend)
    else:
        text = to_dot(prog, args.unfold, keep, legend=legend, focus=focus)
    if fmt is None:
        sys.stdout.write(text)
        return 0
    if dot_exe is None:
        with open(args.output, "w", encoding="utf-8", newline="\n") as f:
            f.write(text)
        return 0
    try:
        r = subprocess.run([dot_exe, f"-T{fmt}", "-o", args.output], input=text.encode(),
                           capture_output=True)
    except OSError as e:
        print(f"blc graph: error: cannot run `dot`: {e}", file=sys.stderr)
        return 1
    if r.returncode != 0:
        msg = r.stderr.decode(errors="replace").strip().splitlines()
        print(f"blc graph: error: dot failed: {msg[0] if msg else r.returncode}", file=sys.stderr)
        return 1
    return 0
