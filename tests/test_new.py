"""`blc new`: the starter project builds with strict flags and runs at its tick rate."""
import pathlib
import shutil
import subprocess
import sys
import time

import pytest
from blc_in_process import blc_here

ROOT = pathlib.Path(__file__).resolve().parent.parent


def blc(*args, cwd):
    """`python -m blc ARGS` in cwd, a process of its own (blc_here: blc's main() in this one)."""
    return subprocess.run([sys.executable, "-m", "blc", *map(str, args)], capture_output=True,
                          text=True, cwd=cwd)


@pytest.mark.skipif(shutil.which("make") is None or shutil.which("gcc") is None,
                    reason="make and gcc are needed")
def test_the_starter_project_builds_and_runs_in_real_time(tmp_path):
    r = blc("new", "blinky", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    proj = tmp_path / "blinky"
    assert sorted(p.name for p in proj.iterdir()) == ["Makefile", "blinky.bl", "main.c"]
    r = subprocess.run(["make", f"BLC={sys.executable} -m blc", "CC=gcc",
                        "CFLAGS=-std=c99 -pedantic -Wall -Wextra -Werror -O2"],
                       capture_output=True, text=True, cwd=proj)
    assert r.returncode == 0, r.stdout + r.stderr
    t0 = time.monotonic()
    r = subprocess.run(["./blinky", "12"], capture_output=True, text=True, cwd=proj, timeout=30)
    took = time.monotonic() - t0
    assert r.returncode == 0, r.stderr
    # lit flips on each tick that is a multiple of 10, from tick 0; the safe posture ends it
    assert r.stdout == "tick 0: led on\ntick 10: led off\nsafe: led off\n"
    assert took >= 1.1, f"12 ticks at 10 Hz took {took:.2f} s"   # paced, not flat out
    # the starter is in the canonical layout
    assert blc_here("fmt", "--check", proj / "blinky.bl", cwd=tmp_path).returncode == 0


@pytest.mark.parametrize("name, says", [
    ("2fast", "a letter, then letters, digits or `_`"),
    ("wire", "`wire` is a reserved word of BL"),
    ("while", "`while` is a keyword of C"),
])
def test_a_name_that_cannot_be_a_program_is_refused(tmp_path, name, says):
    r = blc_here("new", name, cwd=tmp_path)
    assert r.returncode == 1
    assert says in r.stderr
    assert not (tmp_path / name).exists()


def test_an_existing_folder_is_left_alone(tmp_path):
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "notes.txt").write_text("keep")
    r = blc_here("new", "mine", cwd=tmp_path)
    assert r.returncode == 1 and "already exists" in r.stderr
    assert [p.name for p in (tmp_path / "mine").iterdir()] == ["notes.txt"]


def _block(text: str, lang: str, after: str) -> str:
    start = text.index(f"```{lang}\n", text.index(after)) + len(lang) + 4
    return text[start:text.index("```", start)]


def test_c_api_shows_the_starters_main_c():
    from blc.new import MAIN_C
    doc = (ROOT / "docs" / "c-api.md").read_text()
    assert _block(doc, "c", "## A complete main.c") == MAIN_C.format(name="blink")


@pytest.mark.skipif(shutil.which("gcc") is None, reason="gcc is not installed")
def test_the_documented_main_c_runs_the_readmes_program(tmp_path):
    readme = (ROOT / "README.md").read_text()
    (tmp_path / "blink.bl").write_text(_block(readme, "", "# blc"))
    (tmp_path / "main.c").write_text(_block((ROOT / "docs" / "c-api.md").read_text(), "c",
                                            "## A complete main.c"))
    r = blc("blink.bl", "-o", "blink.c", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    r = subprocess.run(["gcc", "-std=c99", "-pedantic", "-Wall", "-Wextra", "-Werror",
                        f"-I{ROOT / 'runtime_c' / 'include'}", "main.c", "blink.c", "-o",
                        "blink"], capture_output=True, text=True, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    r = subprocess.run(["./blink", "5"], capture_output=True, text=True, cwd=tmp_path,
                       timeout=30)
    # the button is never pressed (main.c reads 0), so the hold timer never runs: led stays off
    assert (r.returncode, r.stdout) == (0, "tick 0: led off\nsafe: led off\n")
