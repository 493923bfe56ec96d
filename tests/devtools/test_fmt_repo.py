"""`blc fmt`'s layout is the repository's: every .bl file and every BL block of the docs that
parses is already in it (4 spaces a level; a block written on one line stays on one line)."""
import pathlib
import subprocess

import pytest

from blc.fmt import FormatError, format_text

from .conftest import formatted

ROOT = pathlib.Path(__file__).resolve().parent.parent.parent
# fixtures that exist to be formatted (their formatted form is a golden beside them)
UNFORMATTED = {"tests/devtools/programs/messy.bl"}
DOCS = ["README.md", "docs/language.md", "docs/diagnostics.md", "docs/c-api.md",
        "docs/editors.md", "sim_harness/README.md"]


def _tracked_bl():
    r = subprocess.run(["git", "ls-files", "*.bl"], capture_output=True, text=True, cwd=ROOT)
    if r.returncode != 0:
        return sorted(str(p.relative_to(ROOT)) for p in ROOT.rglob("*.bl")
                      if ".venv" not in p.parts and "build" not in p.parts)
    return r.stdout.split()


def _blocks(text: str):
    """(line, source) of each ``` block marked `bl` or unmarked."""
    lines = text.splitlines(True)
    k = 0
    while k < len(lines):
        if lines[k].startswith("```"):
            lang = lines[k][3:].strip().split(" ")[0]
            j = k + 1
            while j < len(lines) and not lines[j].startswith("```"):
                j += 1
            if lang in ("bl", ""):
                yield k + 2, "".join(lines[k + 1:j])
            k = j + 1
        else:
            k += 1


def _unformatted(items):
    bad = []
    for where, text in items:
        try:
            if formatted(text) != text:
                bad.append(where)
        except FormatError:     # does not parse (a fragment, a syntax-error case)
            pass
    return bad


def test_every_bl_file_that_parses_is_formatted():
    files = [f for f in _tracked_bl() if f not in UNFORMATTED]
    assert len(files) > 40
    bad = _unformatted((f, (ROOT / f).read_text(encoding="utf-8")) for f in files)
    assert not bad, f"run `blc fmt` on: {' '.join(bad)}"


def test_every_bl_block_of_the_docs_that_parses_is_formatted():
    items = [(f"{doc}:{line}", src) for doc in DOCS
             for line, src in _blocks((ROOT / doc).read_text(encoding="utf-8"))]
    assert len(items) > 50
    bad = _unformatted(items)
    assert not bad, f"blocks not in blc fmt's layout: {', '.join(bad)}"


@pytest.mark.parametrize("src, want", [
    # written on one line, kept on one line
    ("behavior B { out o: i16; always { send o(1); } }\n",
     "behavior B { out o: i16; always { send o(1); } }\n"),
    # written over lines: one statement a line, 4 spaces a level
    ("behavior B {\n  out o: i16;\n  always { send o(1); }\n}\n",
     "behavior B {\n    out o: i16;\n    always { send o(1); }\n}\n"),
    ("fn f(x: i16) -> i16 {\n  if x > 0 { return 1; } else { return 2; }\n}\n",
     "fn f(x: i16) -> i16 {\n    if x > 0 { return 1; } else { return 2; }\n}\n"),
])
def test_one_line_blocks_stay_and_levels_are_four_spaces(src, want):
    assert format_text(src) == want


def test_a_one_line_block_too_wide_is_laid_out_over_lines():
    long = "behavior B { out o: i16; always { send o(" + " + ".join(["1"] * 40) + "); } }\n"
    out = format_text(long)
    assert out.splitlines()[:2] == ["behavior B {", "    out o: i16;"]
    assert format_text(out) == out
