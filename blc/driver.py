"""The pipeline from a path to checked IR, shared by the CLI, the tests and the harness."""
from __future__ import annotations

import os
import sys

from .check import check_program
from .diagnostics import CompileError, Reporter
from .loader import load_program


# The checker recurses over the syntax tree, at most parse.MAX_DEPTH levels of it, a few
# Python frames a level.
sys.setrecursionlimit(max(sys.getrecursionlimit(), 8000))


def compile_ir(path: str, include=(), werror=False):
    """Returns (program or None, reporter)."""
    rep = Reporter(werror)
    try:
        units = load_program(path, list(include), rep)
        if units is None:
            return None, rep
        stem = os.path.splitext(os.path.basename(path))[0]
        name = "".join(c if c.isalnum() or c == "_" else "_" for c in stem) or "prog"
        if name[0].isdigit():
            name = "p_" + name
        prog = check_program(units, rep, name)
        if rep.has_errors:
            return None, rep
        return prog, rep
    except CompileError:
        return None, rep


def parse_only(path: str, include=()):
    """The AST of the root file and its imports, as text (for --emit ast)."""
    rep = Reporter()
    try:
        units = load_program(path, list(include), rep)
    except CompileError:
        units = None
    if units is None:
        return None, rep
    from .astdump import dump_units
    return dump_units(units), rep
