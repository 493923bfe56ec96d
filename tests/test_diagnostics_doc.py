"""docs/diagnostics.md: every code blc can emit has an entry, and each entry's example is true.

An entry is a `## BLxxxx: title` section holding a ```bl example and a ```text block with what
blc prints for it. The example must report its code with the severity shown, and the text must
be blc's output; `pytest --update-golden` rewrites the text blocks (read `git diff` after).
"""
from __future__ import annotations

import pathlib
import re

import pytest

from blc.driver import compile_ir

ROOT = pathlib.Path(__file__).resolve().parent.parent
DOC = ROOT / "docs" / "diagnostics.md"
CODE = re.compile(r"BL\d{4}")
SECTION = re.compile(r"^## (BL\d{4}):.*?(?=^## |\Z)", re.M | re.S)
EXAMPLE = re.compile(r"^```bl(?: (?P<enc>[\w-]+))?\n(?P<src>.*?)^```\n", re.M | re.S)
OUTPUT = re.compile(r"^```text\n(?P<out>.*?)^```\n", re.M | re.S)
FILE_MARK = re.compile(r"^// file: (\S+)[ \t]*$")


def _sections() -> dict[str, str]:
    out = {}
    for m in SECTION.finditer(DOC.read_text(encoding="utf-8")):
        assert m.group(1) not in out, f"{m.group(1)} has two entries"
        out[m.group(1)] = m.group(0)
    return out


def _codes_in_blc() -> set[str]:
    """Every code the compiler's source mentions (diagnostics, and the CLI's own BL0005)."""
    codes = set()
    for p in (ROOT / "blc").rglob("*.py"):
        codes |= set(CODE.findall(p.read_text(encoding="utf-8")))
    return codes


def _files(src: str) -> list[tuple[str, str]]:
    """An example's files: `example.bl`, then one per `// file: NAME` line."""
    files, name, lines = [], "example.bl", []
    for line in src.splitlines(keepends=True):
        m = FILE_MARK.match(line)
        if m:
            files.append((name, "".join(lines)))
            name, lines = m.group(1), []
        else:
            lines.append(line)
    files.append((name, "".join(lines)))
    return files


SECTIONS = _sections()


def test_every_code_blc_can_emit_is_documented():
    missing = sorted(_codes_in_blc() - set(SECTIONS))
    assert not missing, f"codes without an entry in docs/diagnostics.md: {missing}"


def test_every_documented_code_exists_in_blc():
    stale = sorted(set(SECTIONS) - _codes_in_blc())
    assert not stale, f"docs/diagnostics.md documents codes blc no longer has: {stale}"


def test_entries_are_in_code_order():
    assert list(SECTIONS) == sorted(SECTIONS)


@pytest.mark.parametrize("code", sorted(SECTIONS))
def test_example_reports_its_code(code, tmp_path, monkeypatch, update_golden):
    section = SECTIONS[code]
    ex, shown = EXAMPLE.search(section), OUTPUT.search(section)
    assert ex is not None, f"{code}: no ```bl example"
    assert shown is not None, f"{code}: no ```text block with blc's output"
    for name, text in _files(ex.group("src")):
        (tmp_path / name).write_bytes(text.encode(ex.group("enc") or "utf-8"))
    monkeypatch.chdir(tmp_path)
    prog, rep = compile_ir("example.bl")
    got = {d.code: d.severity for d in rep.diags}
    assert code in got, f"{code}'s example reports {sorted(got) or 'nothing'}:\n{rep.render()}"
    header = re.match(r"(error|warning)\[(BL\d{4})\]", shown.group("out"))
    assert header and header.group(2) == code, f"{code}: output block starts with another code"
    assert got[code] == header.group(1), f"{code} is reported as {got[code]}"
    actual = rep.render().replace(str(ROOT), "<blc>") + "\n"
    if update_golden:
        doc = DOC.read_text(encoding="utf-8")
        new_section = section.replace(shown.group(0), f"```text\n{actual}```\n", 1)
        DOC.write_text(doc.replace(section, new_section, 1), encoding="utf-8")
        return
    assert shown.group("out") == actual, \
        f"{code}: docs/diagnostics.md shows other text (refresh with --update-golden)"
