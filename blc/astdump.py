"""A readable dump of the syntax tree (blc --emit ast)."""
from __future__ import annotations

import dataclasses

from .source import Span


def dump_units(units) -> str:
    out = []
    for u in units:
        out.append(f"file {u.span.file.display}")
        for it in u.items:
            _node(it, 1, out)
    return "\n".join(out) + "\n"


def _node(n, depth, out, label=""):
    ind = "  " * depth
    if isinstance(n, Span):
        return
    if isinstance(n, tuple) and all(isinstance(x, (str, Span)) for x in n):
        out.append(f"{ind}{label}" + " ".join(repr(x) for x in n if isinstance(x, str)))
        return
    if dataclasses.is_dataclass(n) and not isinstance(n, type):
        fields = [f for f in dataclasses.fields(n) if f.name != "span"]
        simple = []
        nested = []
        for f in fields:
            v = getattr(n, f.name)
            if isinstance(v, Span) or v is None:
                continue
            if isinstance(v, (str, int, float, bool)):
                simple.append(f"{f.name}={v!r}")
            else:
                nested.append((f.name, v))
        line = n.span.where().rsplit(":", 2)
        out.append(f"{ind}{label}{type(n).__name__} @{line[-2]}:{line[-1]}"
                   + (" " + " ".join(simple) if simple else ""))
        for name, v in nested:
            _node(v, depth + 1, out, name + ": ")
    elif isinstance(n, (list, tuple)):
        if not n:
            return
        out.append(f"{ind}{label}[{len(n)}]")
        for x in n:
            _node(x, depth + 1, out)
    else:
        out.append(f"{ind}{label}{n!r}")
