"""blc as a user installs it: a wheel into a fresh venv, then a program importing genghis.bl
compiled, built with gcc against `blc --include-dir` and run, all away from the checkout."""
import os
import pathlib
import shutil
import subprocess
import sys
import sysconfig

import pytest

ROOT = pathlib.Path(__file__).resolve().parent.parent

PROGRAM = """\
program sway at 50 hz;
import "genghis.bl";

behavior Sway {
  out a: [i16; 6];
  var t: i16 = 0;
  always {
    t = t + 10;
    send a([t; 6]);
  }
}

wire Sway.a -> alpha;
"""

MAIN_C = r"""
#include <stdio.h>
#include "sway.h"

int main(void) {
  sway_state s;
  sway_sensors in = {0};
  sway_actuators out;
  int k;
  sway_init(&s);
  for (k = 0; k < 3; k++) {
    sway_tick(&s, &in, &out);
    printf("%d %d\n", out.alpha.v[0], out.beta.v[5]);
  }
  printf("%lu hz\n", sway_tick_hz());
  return 0;
}
"""

# what a wheel is built from: pyproject.toml and setup.py name nothing else
SOURCES = ["pyproject.toml", "setup.py", "MANIFEST.in", "README.md", "blc", "sim_harness",
           "stdlib_bl", "runtime_c", "docs/diagnostics.md"]


def _dep_dirs():
    """The installed folders of blc's dependencies (lark, jinja2 and markupsafe under it)."""
    import jinja2
    import lark
    import markupsafe
    return [pathlib.Path(m.__file__).parent for m in (lark, jinja2, markupsafe)]


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    try:
        import setuptools
    except ImportError:
        pytest.skip("setuptools is not installed (it comes with the test extras)")
    if tuple(int(x) for x in setuptools.__version__.split(".")[:2]) < (70, 1):
        pytest.skip(f"setuptools {setuptools.__version__} cannot build a wheel without the "
                    "`wheel` package; the test extras ask for setuptools>=70.1")
    tmp = tmp_path_factory.mktemp("install")
    src = tmp / "src"
    for rel in SOURCES:
        a, b = ROOT / rel, src / rel
        b.parent.mkdir(parents=True, exist_ok=True)
        if a.is_dir():
            shutil.copytree(a, b, ignore=shutil.ignore_patterns("__pycache__", "*.pyc", "*.o"))
        else:
            shutil.copyfile(a, b)
    r = subprocess.run([sys.executable, "-m", "pip", "wheel", "-v", "--no-build-isolation",
                        "--no-deps", "--no-index", "-w", str(tmp / "wheels"), str(src)],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
    # setuptools warns (shown with -v) of folders it finds but was not told about: none left
    assert "is absent from the `packages` configuration" not in r.stdout + r.stderr
    wheel = next((tmp / "wheels").glob("blc-*.whl"))
    venv = tmp / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True)
    py = venv / "bin" / "python"
    r = subprocess.run([sys.executable, "-m", "pip", "--python", str(py), "install", "-q",
                        "--no-index", "--no-deps", str(wheel)], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
    # the dependencies from this environment, and nothing else of it (not the checkout's blc)
    deps = tmp / "deps"
    deps.mkdir()
    for d in _dep_dirs():
        (deps / d.name).symlink_to(d)
    purelib = subprocess.run([str(py), "-c", "import sysconfig; print(sysconfig.get_paths()"
                              "['purelib'])"], capture_output=True, text=True, check=True)
    pathlib.Path(purelib.stdout.strip(), "deps.pth").write_text(f"{deps}\n")
    return venv


def _run(venv, *args, cwd):
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    env["PATH"] = f"{venv / 'bin'}{os.pathsep}{env.get('PATH', '')}"
    return subprocess.run(list(args), capture_output=True, text=True, cwd=cwd, env=env)


def test_the_wheel_carries_the_runtime_and_the_stdlib(installed, tmp_path):
    r = _run(installed, "python", "-c", "import blc, blc.paths as p; print(blc.__file__); "
             "print(p.STDLIB); print(p.INCLUDE)", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    for line in r.stdout.split():
        assert pathlib.Path(line).is_relative_to(installed), r.stdout
        assert not pathlib.Path(line).is_relative_to(ROOT), r.stdout
    inc = _run(installed, "blc", "--include-dir", cwd=tmp_path)
    assert inc.returncode == 0, inc.stderr
    inc = pathlib.Path(inc.stdout.strip())
    assert inc.is_relative_to(installed)
    for h in ("bl_runtime.h", "bl_config.h", "bl_serial.h"):
        assert (inc / h).is_file(), h
    for c in ("posix_host.c", "bl_serial.c", "avr.c", "boards/default.h"):
        assert (inc.parent / "platform" / c).is_file(), c
    # the long explanations come from the package's copy of docs/diagnostics.md
    r = _run(installed, "blc", "--explain", "BL0101", cwd=tmp_path)
    assert r.returncode == 0 and r.stdout.startswith("## BL0101: unknown name\n"), r.stderr


@pytest.mark.skipif(shutil.which("gcc") is None, reason="gcc is not installed")
def test_an_installed_blc_builds_and_runs_a_program_importing_genghis(installed, tmp_path):
    (tmp_path / "sway.bl").write_text(PROGRAM)
    (tmp_path / "main.c").write_text(MAIN_C)
    r = _run(installed, "blc", "sway.bl", "-o", "sway.c", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    inc = _run(installed, "blc", "--include-dir", cwd=tmp_path).stdout.strip()
    r = _run(installed, "gcc", "-std=c99", "-pedantic", "-Wall", "-Wextra", "-Werror",
             f"-I{inc}", "main.c", "sway.c", "-o", "sway", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    r = _run(installed, "./sway", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert r.stdout == "10 0\n20 0\n30 0\n50 hz\n"


def _sim_deps():
    """This environment's site-packages (numpy, mujoco, matplotlib) for the installed venv's
    PYTHONPATH, None without the sim extras. It holds no blc or sim_harness: the editable install's
    finder is a .pth file, which Python reads in site folders only, not on PYTHONPATH."""
    try:
        import matplotlib
        import mujoco
        import numpy
    except ImportError:
        return None
    site = pathlib.Path(numpy.__file__).parent.parent
    for m in (mujoco, matplotlib):
        if pathlib.Path(m.__file__).parent.parent != site:
            return None
    assert not (site / "blc").exists() and not (site / "sim_harness").exists()
    return site


@pytest.mark.skipif(shutil.which("gcc") is None, reason="gcc is not installed")
def test_an_installed_sim_harness_builds_a_controller_with_the_packaged_runtime(installed,
                                                                                 tmp_path):
    deps = _sim_deps()
    if deps is None:
        pytest.skip("numpy and mujoco are not installed (the sim extras)")
    (tmp_path / "sway.bl").write_text(PROGRAM)
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    env.update(PYTHONPATH=str(deps), XDG_CACHE_HOME=str(tmp_path / "cache"))
    env["PATH"] = f"{installed / 'bin'}{os.pathsep}{env.get('PATH', '')}"
    py = str(installed / "bin" / "python")
    r = subprocess.run([py, "-m", "sim_harness", "--program", "sway.bl", "--terrain", "flat",
                        "--seed", "0", "--duration", "0.2", "--out", "out"],
                       capture_output=True, text=True, cwd=tmp_path, env=env)
    assert r.returncode == 0, r.stdout + r.stderr
    r = subprocess.run([py, "-c", "import sim_harness, sim_harness.controller as c, "
                        "sim_harness.servo as s; print(sim_harness.__file__); print(c.RUNTIME); "
                        "print(c.BUILD); print(s.BUILD)"],
                       capture_output=True, text=True, cwd=tmp_path, env=env)
    assert r.returncode == 0, r.stdout + r.stderr
    pkg, runtime, build, servo_build = r.stdout.split()
    assert pathlib.Path(pkg).is_relative_to(installed)
    assert pathlib.Path(runtime).is_relative_to(installed), runtime
    assert (pathlib.Path(runtime) / "include" / "bl_runtime.h").is_file()
    # the run built the controller, servo.c and sensors.c there, not in the checkout
    built = sorted(p.name for p in (tmp_path / "cache" / "blc" / "sim").glob("*/*.so"))
    assert any(n.startswith("libsway") for n in built), built
    assert "libgenghis_servo.so" in built, built
    for b in (build, servo_build):
        assert pathlib.Path(b).is_relative_to(tmp_path / "cache"), b


def test_the_readme_says_how_to_get_blc_on_path_and_it_does():
    """README: after `make test`, `. .venv/bin/activate` puts the checkout's blc on PATH (the
    wheel tests above are its `pipx install .` / `pip install .` line)."""
    readme = (ROOT / "README.md").read_text()
    assert "Every command in this README assumes\n`blc` is on your `PATH`" in readme
    block = readme.split("`blc` is on your `PATH`; get it there with one of\n\n```\n")[1]
    lines = [x.split("#")[0].strip() for x in block.split("```")[0].splitlines()]
    assert ". .venv/bin/activate" in lines and "pipx install ." in lines
    venv = pathlib.Path(sys.prefix)
    if venv.resolve() != (ROOT / ".venv").resolve():
        pytest.skip("not run from the checkout's .venv (make test makes it)")
    env = {k: v for k, v in os.environ.items() if k not in ("VIRTUAL_ENV",)}
    env["PATH"] = "/usr/bin:/bin"          # a fresh shell: no venv on PATH
    r = subprocess.run(["bash", "-c", ". .venv/bin/activate && command -v blc && blc --version"],
                       cwd=ROOT, capture_output=True, text=True, env=env)
    assert r.returncode == 0, r.stderr
    where, version = r.stdout.splitlines()[:2]
    assert pathlib.Path(where).resolve() == (ROOT / ".venv" / "bin" / "blc").resolve()
    assert version.startswith("blc ")
