"""blc's command line run inside the test process: main(ARGS) from a folder, stdout and stderr
captured as a pipe captures them (not a terminal), argparse's exits caught.

A `python -m blc` process costs about a second of CPU before blc does anything (Python, lark's
grammar); a test of what blc prints or returns gets the same from main(), which is all that
blc/__main__.py runs. Tests of the process itself (determinism across hash seeds, no traceback,
writing into a pipe, the entry point) keep a real process.
"""
from __future__ import annotations

import contextlib
import io
import os
import pathlib
from types import SimpleNamespace

ROOT = pathlib.Path(__file__).resolve().parent.parent


def blc_here(*args, cwd=ROOT, env=None):
    """(returncode, stdout, stderr) of blc's main(ARGS) run in `cwd` with NO_COLOR unset and env
    added, as subprocess.run would give them."""
    from blc.cli import main
    saved = dict(os.environ)
    here = os.getcwd()
    out, err = io.StringIO(), io.StringIO()
    try:
        os.environ.pop("NO_COLOR", None)
        os.environ.update(env or {})
        os.chdir(cwd)
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                rc = main([str(a) for a in args])
            except SystemExit as e:         # argparse: usage errors, --version
                rc = e.code if isinstance(e.code, int) else (0 if e.code is None else 2)
    finally:
        os.chdir(here)
        os.environ.clear()
        os.environ.update(saved)
    return SimpleNamespace(returncode=rc, stdout=out.getvalue(), stderr=err.getvalue())
