"""One build of each (program, compiler, flags) for the whole test run.

compile_to_library (blc/binding.py) runs blc and then the C compiler; several test files build
the same program the same way (tests/run/test_direct.py, test_unroll.py, test_compilers.py and
the `build` fixture all build walk.bl or the programs of tests/run/programs with gcc and the
default flags). `compiled` gives each such build its own folder, made once, and hands the same
library to every test that asks for it. A library holds no state (a Controller allocates its
own), so sharing it keeps the tests apart.

The key is the program's absolute path and text with every argument: a test that writes a new
program at a new path, or changes a flag, gets its own build.
"""
from __future__ import annotations

import atexit
import hashlib
import os
import shutil
import tempfile

from blc.binding import compile_to_library

_root: str | None = None
_built: dict[tuple, tuple[str, dict, str]] = {}


def _folder(key: tuple) -> str:
    global _root
    if _root is None:
        _root = tempfile.mkdtemp(prefix="blc-tests-")
        atexit.register(shutil.rmtree, _root, True)
    d = os.path.join(_root, hashlib.sha256(repr(key).encode()).hexdigest()[:16])
    os.makedirs(d, exist_ok=True)
    return d


def compiled(bl_path, cc: str = "gcc", cflags=(), plain: bool = False, include=(),
             werror: bool = True):
    """compile_to_library(bl_path, ...) built once a run: (library path, manifest, c path).
    The manifest is the build's own dict: copy it before changing it."""
    path = os.path.abspath(str(bl_path))
    with open(path, "rb") as f:
        text = hashlib.sha256(f.read()).hexdigest()
    key = (path, text, cc, tuple(cflags), plain, tuple(include), werror)
    if key not in _built:
        _built[key] = compile_to_library(path, _folder(key), cc=cc, include=include,
                                         cflags=cflags, werror=werror, plain=plain)
    return _built[key]
