"""Tests of the tools around the compiler: graph, fmt, traces, explain, the language server."""
import pathlib
import sys

ROOT = pathlib.Path(__file__).resolve().parent.parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

PROGRAMS = pathlib.Path(__file__).resolve().parent / "programs"
GOLDEN = pathlib.Path(__file__).resolve().parent / "golden"

_formatted: dict = {}


def formatted(text: str, path: str = "<input>") -> str:
    """blc.fmt.format_text(text, path), worked out once a run for each text: test_fmt.py and
    test_fmt_repo.py format every .bl file of the repository several ways (parses, idempotent,
    the program unchanged, the repository in the layout), which was the same work five times
    over. The layout is a function of the text alone (the path only names the file in an
    error), so a text that does not parse is formatted again, to raise its FormatError with
    this caller's path."""
    from blc.fmt import format_text
    if text not in _formatted:
        try:
            _formatted[text] = format_text(text, path)
        except Exception:
            _formatted[text] = None
            raise
    if _formatted[text] is None:
        return format_text(text, path)      # raises FormatError, naming path
    return _formatted[text]
