"""Writes docs/diagnostics-before-after.md: what blc prints for each of the twelve common mistakes
(tests/golden/mistake*.bl), before the diagnostics work of issue 15 and now.

    git worktree add --detach /tmp/old 7b985d9      # the last commit before 64d021d
    python tools/diagnostics_before_after.py --old /tmp/old > docs/diagnostics-before-after.md
    git worktree remove --force /tmp/old

"Before" runs the old checkout's blc (`python -m blc --check`, its own stdlib_bl) on a copy of
each mistake placed at the same path in it; "after" runs this checkout's. Both with NO_COLOR set,
from the checkout's root, so the paths read alike. tests/test_diagnostics_ux.py checks that the
"after" texts are still what blc prints.
"""
from __future__ import annotations

import argparse
import os
import pathlib
import shutil
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parent.parent
GOLDEN = ROOT / "tests" / "golden"
HEAD = """# The twelve common mistakes: blc's diagnostics before and after

Each of tests/golden/mistake01..12 is a mistake people make in their first programs; the text
below is what `blc --check FILE` prints for it (standard error, colour off). **Before** is blc at
commit {old} (the last before the diagnostics work of issue 15, commit 64d021d); **after** is blc
today. Refreshed by `tools/diagnostics_before_after.py` (its docstring says how);
`tests/test_diagnostics_ux.py` checks that every "after" block is still what blc prints.

What changed, in short: a name that is not found gets `help: did you mean ...?` (mistakes 1, 2,
3, 4, 5, 7, 12); a reserved word used as a name says that it is reserved (6); a missing return
points at the condition whose false branch falls off the end, not at the function's header (8);
a note that points at a place shows that place's line (8, 9, 10, 11); a refused wire no longer
also warns that a port is never wired (3, 12); the output ends with the count of errors and
warnings.
"""


def cases():
    return sorted(GOLDEN.glob("mistake*.bl"))


def run_blc(checkout: pathlib.Path, rel: str) -> tuple[str, int]:
    env = dict(os.environ, NO_COLOR="1", PYTHONPATH=str(checkout))
    r = subprocess.run([sys.executable, "-m", "blc", "--check", rel], capture_output=True,
                       text=True, cwd=checkout, env=env)
    return r.stderr.rstrip("\n"), r.returncode


def after(path: pathlib.Path) -> str:
    """What this checkout's blc prints for one mistake, as the note shows it."""
    text, rc = run_blc(ROOT, str(path.relative_to(ROOT)))
    return f"{text}\n(exit {rc})"


def before(old: pathlib.Path, path: pathlib.Path) -> str:
    rel = path.relative_to(ROOT)
    dest = old / rel
    dest.parent.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(path, dest)
    text, rc = run_blc(old, str(rel))
    return f"{text}\n(exit {rc})"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--old", required=True, type=pathlib.Path,
                    help="a checkout (git worktree) of the commit before the diagnostics work")
    a = ap.parse_args(argv)
    old = a.old.resolve()
    rev = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                         cwd=old).stdout.strip() or str(old)
    out = [HEAD.format(old=rev)]
    for path in cases():
        src = path.read_text()
        out.append(f"## {path.stem}\n\n{src.splitlines()[0].lstrip('/ ').strip()}\n\n"
                   f"```bl\n{src}```\n\nBefore:\n\n```text\n{before(old, path)}\n```\n\n"
                   f"After:\n\n```text\n{after(path)}\n```\n")
    sys.stdout.write("\n".join(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
