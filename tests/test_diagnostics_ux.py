"""How diagnostics read: suggestions, colour, the closing count, --explain, no cascades.

The texts of the twelve common mistakes are goldens (tests/golden/mistake*.bl); these tests
check the machinery behind them."""
import os
import pathlib
import re
import subprocess
import sys

import pytest

from blc.diagnostics import _distance, nearest, summary
from blc.driver import compile_ir
from blc_in_process import blc_here

ROOT = pathlib.Path(__file__).resolve().parent.parent
GOLDEN = ROOT / "tests" / "golden"


def blc(*args, env=None):
    """`python -m blc ARGS` from the checkout's root, a process of its own."""
    e = {k: v for k, v in os.environ.items() if k != "NO_COLOR"}
    e.update(env or {})
    return subprocess.run([sys.executable, "-m", "blc", *map(str, args)], capture_output=True,
                          text=True, cwd=ROOT, env=e)


@pytest.mark.parametrize("a, b, d", [("near", "near", 0), ("nera", "near", 1),
                                     ("rnage", "range", 1), ("hodl", "hold", 1),
                                     ("Avod", "Avoid", 1), ("speed", "spend", 1),
                                     ("kitten", "sitting", 3), ("", "abc", 3)])
def test_edit_distance_counts_a_swap_as_one(a, b, d):
    assert _distance(a, b) == d == _distance(b, a)


def test_nearest_is_near_enough_or_nothing():
    assert nearest("nera", ["range", "near", "speed"]) == "near"
    assert nearest("SPEED", ["speed", "sped"]) == "speed"         # case alone comes first
    assert nearest("x", ["y", "xy"]) is None                      # too short to guess
    assert nearest("no_such_file", ["gestures", "genghis", "legs"]) is None
    assert nearest("genghs", ["gestures", "genghis", "legs"]) == "genghis"
    assert nearest("near", ["near"]) is None                      # itself is no suggestion


def test_summary_counts_and_plurals():
    class D:
        def __init__(self, sev):
            self.severity = sev
    assert summary([D("error")]) == "1 error"
    assert summary([D("error"), D("error"), D("warning")]) == "2 errors, 1 warning"
    assert summary([D("warning")] * 3) == "3 warnings"


def test_the_cli_ends_with_the_count():
    r = blc("--check", GOLDEN / "err_cycle_downstream.bl")
    assert r.returncode == 1
    assert r.stderr.rstrip().splitlines()[-1] == \
        "blc: tests/golden/err_cycle_downstream.bl: 1 error, 1 warning"
    r = blc("--check", GOLDEN / "warn_unwired.bl")
    assert r.returncode == 0 and r.stderr.rstrip().endswith(": 2 warnings"), r.stderr
    r = blc("--check", GOLDEN / "c_minimal.bl")
    assert (r.returncode, r.stderr) == (0, "")


ANSI = re.compile(r"\x1b\[[0-9;]*m")


def test_colour_only_when_asked_or_on_a_terminal():
    bad = GOLDEN / "mistake01_typo_value.bl"
    plain = blc_here("--check", bad).stderr             # not a terminal: auto means none
    assert not ANSI.search(plain)
    coloured = blc_here("--check", "--color", "always", bad).stderr
    assert "\x1b[1;31merror[BL0101]\x1b[0m" in coloured
    assert ANSI.sub("", coloured) == plain                  # the same text, painted
    assert blc_here("--check", "--color", "always", bad, env={"NO_COLOR": "1"}).stderr == coloured
    assert not ANSI.search(blc_here("--check", "--color", "never", bad).stderr)


def test_auto_colour_follows_the_terminal_and_no_color():
    from blc.cli import use_color

    class Tty:
        def isatty(self):
            return True
    os.environ.pop("NO_COLOR", None)
    assert use_color("auto", Tty()) is True
    os.environ["NO_COLOR"] = "1"
    try:
        assert use_color("auto", Tty()) is False
        assert use_color("always", Tty()) is True
    finally:
        del os.environ["NO_COLOR"]
    assert use_color("auto", sys.stderr if not sys.stderr.isatty() else open(os.devnull)) is False


def test_explain_prints_the_docs_entry():
    doc = (ROOT / "docs" / "diagnostics.md").read_text()
    start = doc.index("## BL0301:")
    entry = doc[start:doc.index("\n## ", start)].rstrip() + "\n"
    for code in ("BL0301", "bl0301", "0301"):
        r = blc_here("--explain", code)
        assert (r.returncode, r.stdout) == (0, entry)
    r = blc_here("--explain", "BL0999")
    assert r.returncode == 2 and "no diagnostic `BL0999`" in r.stderr and "BL0301" in r.stderr


def test_secondary_spans_show_their_own_lines():
    r = blc_here("--check", GOLDEN / "mistake10_same_priority.bl")
    lines = r.stderr.splitlines()
    k = lines.index("note: first writer")
    assert lines[k + 1:k + 5] == [
        "  --> tests/golden/mistake10_same_priority.bl:12:1", "   |",
        "12 | wire Cruise.speed -> speed;", "   | ---------------------------"]


@pytest.mark.parametrize("case, hidden", [("mistake03_typo_port", "BL0901"),
                                          ("mistake12_typo_behavior", "BL0902")])
def test_a_refused_wire_does_not_cascade_into_unwired_ports(case, hidden, monkeypatch, tmp_path):
    monkeypatch.chdir(ROOT)
    _prog, rep = compile_ir(f"tests/golden/{case}.bl")
    assert [d.code for d in rep.diags] == ["BL0101"]
    # without the misspelt wire the port is unwired indeed, and said to be
    text = (GOLDEN / f"{case}.bl").read_text()
    (tmp_path / "cut.bl").write_text("".join(line for line in text.splitlines(True)
                                             if "~ERROR" not in line))
    _prog, rep = compile_ir(str(tmp_path / "cut.bl"))
    assert [d.code for d in rep.diags] == [hidden]


def _after_blocks():
    """{mistake: the text under its "After:"} of docs/diagnostics-before-after.md."""
    doc = (ROOT / "docs" / "diagnostics-before-after.md").read_text()
    blocks = {}
    for section in doc.split("\n## ")[1:]:
        name = section.split("\n", 1)[0].strip()
        tail = section.split("\nAfter:\n\n```text\n", 1)[1]
        blocks[name] = tail.split("\n```", 1)[0]
    return blocks


def test_the_before_after_note_shows_what_blc_prints_today(monkeypatch, capsys):
    from blc.cli import main
    blocks = _after_blocks()
    assert sorted(blocks) == sorted(p.stem for p in GOLDEN.glob("mistake*.bl"))
    monkeypatch.chdir(ROOT)
    monkeypatch.setenv("NO_COLOR", "1")
    for name, want in sorted(blocks.items()):
        rc = main(["--check", f"tests/golden/{name}.bl"])
        got = capsys.readouterr().err.rstrip("\n") + f"\n(exit {rc})"
        assert got == want, f"{name}: refresh docs/diagnostics-before-after.md " \
                            "(tools/diagnostics_before_after.py)"
