"""`blc fmt`: canonical, idempotent, keeps every comment, never changes the program."""
import io
import pathlib
import sys

import pytest

from blc import fmt
from blc.cli import main
from blc.driver import compile_ir
from blc.ir import dump

from .conftest import GOLDEN, PROGRAMS, ROOT, formatted

SKIP_DIRS = {".venv", "build", "out", ".git", "node_modules"}


def repo_bl_files():
    """Every .bl file in the repository, found when the tests are collected."""
    return sorted(p for p in ROOT.rglob("*.bl")
                  if not SKIP_DIRS & set(p.relative_to(ROOT).parts))


def parses(path):
    try:
        formatted(path.read_text(), str(path))
        return True
    except fmt.FormatError:
        return False


FILES = repo_bl_files()
IDS = [str(p.relative_to(ROOT)) for p in FILES]


@pytest.mark.parametrize("path", FILES, ids=IDS)
def test_idempotent(path):
    if not parses(path):
        pytest.skip("a syntax-error fixture: nothing to format")
    once = formatted(path.read_text(), str(path))
    assert formatted(once, str(path)) == once


@pytest.mark.parametrize("path", FILES, ids=IDS)
def test_program_unchanged(path, tmp_path):
    if not parses(path):
        pytest.skip("a syntax-error fixture: nothing to format")
    src = path.read_text()
    out = formatted(src, str(path))
    if out == src:
        return      # already in the layout (tests/devtools/test_fmt_repo.py): the same text
    before, _rep = compile_ir(str(path))
    if before is None:
        pytest.skip("does not compile on its own")
    copy = tmp_path / path.name
    copy.write_text(out)
    after, rep = compile_ir(str(copy), [str(path.parent)])
    assert after is not None, rep.render()
    assert dump(after) == dump(before)


def test_layout_golden(update_golden):
    out = fmt.format_text((PROGRAMS / "messy.bl").read_text())
    gold = GOLDEN / "messy.formatted.bl"
    if update_golden:
        gold.write_text(out)
    assert out == gold.read_text()


def test_every_comment_kept():
    src = (PROGRAMS / "messy.bl").read_text()
    out = fmt.format_text(src)
    comments = [t.text for t in fmt.tokens(src) if t.comment]
    assert len(comments) == 9
    assert [t.text for t in fmt.tokens(out) if t.comment] == comments
    assert "    in x: i16;   // input\n    out o: i16;  /* out */\n" in out


def test_syntax_error_is_reported(capsys, tmp_path):
    bad = tmp_path / "bad.bl"
    bad.write_text("behavior { }\n")
    assert main(["fmt", str(bad)]) == 1
    assert "error[BL0002]" in capsys.readouterr().err
    assert bad.read_text() == "behavior { }\n"


def test_cli_in_place_check_and_stdin(tmp_path, capsys, monkeypatch):
    a = tmp_path / "a.bl"
    a.write_text((PROGRAMS / "messy.bl").read_text())
    b = tmp_path / "b.bl"
    b.write_text((GOLDEN / "messy.formatted.bl").read_text())
    assert main(["fmt", "--check", str(a), str(b)]) == 1
    assert capsys.readouterr().out.splitlines() == [str(a)]
    assert main(["fmt", str(a), str(b)]) == 0
    assert a.read_text() == b.read_text()
    assert main(["fmt", "--check", str(a), str(b)]) == 0
    monkeypatch.setattr(sys, "stdin", io.StringIO("sensor   s :i16;"))
    assert main(["fmt", "-"]) == 0
    assert capsys.readouterr().out == "sensor s: i16;\n"


def test_repository_is_formatted():
    # the programs people read and copy; tests/ is left alone (goldens hold line:col)
    files = sorted(p for d in ("controllers", "stdlib_bl") for p in pathlib.Path(ROOT, d).rglob("*.bl"))
    bad = [str(p.relative_to(ROOT)) for p in files
           if formatted(p.read_text(), str(p)) != p.read_text()]
    assert not bad, "run `blc fmt " + " ".join(bad) + "`"


def test_a_comment_lined_up_under_a_trailing_comment_stays_with_it():
    src = ("param a: i16 = 1;        // the first line of a note\n"
           "                         // and its second line\n"
           "param bb: i16 = 2;\n")
    out = fmt.format_text(src)
    assert out == ("param a: i16 = 1;  // the first line of a note\n"
                   "                   // and its second line\n"
                   "param bb: i16 = 2;\n")
    assert fmt.format_text(out) == out
