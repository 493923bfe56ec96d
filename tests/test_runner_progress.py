"""make test's progress (tests/runner_progress.py): a line as each group of tests starts, n of N
and the time so far, and the time each group took at the end; nothing more in a CI log."""
import pathlib
import re
import subprocess
import sys

HERE = pathlib.Path(__file__).resolve().parent


def _tree(tmp):
    t = tmp / "tests"
    (t / "alpha").mkdir(parents=True)
    (t / "beta").mkdir()
    (t / "conftest.py").write_text(
        f"import sys\nsys.path.insert(0, {str(HERE)!r})\n"
        "from runner_progress import register\n\n\n"
        "def pytest_configure(config):\n    register(config)\n")
    (t / "test_top.py").write_text("def test_a():\n    pass\n")
    (t / "alpha" / "test_one.py").write_text(
        "import time\n\n\ndef test_b():\n    time.sleep(0.3)\n\n\ndef test_c():\n    pass\n")
    (t / "beta" / "test_two.py").write_text("def test_d():\n    pass\n")


def test_a_line_a_group_and_the_time_of_each(tmp_path):
    _tree(tmp_path)
    r = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "tests"],
                       cwd=tmp_path, capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
    lines = r.stdout.splitlines()
    starts = [x for x in lines if x.startswith("[")]
    assert len(starts) == 3, r.stdout
    # in the order they run (pytest sorts folders and files by name together)
    assert re.fullmatch(r"\[1/3\] tests/alpha: 2 tests, \d+ s elapsed, 0 of 4 done", starts[0])
    assert re.fullmatch(r"\[2/3\] tests/beta: 1 test, \d+ s elapsed, 2 of 4 done", starts[1])
    assert re.fullmatch(r"\[3/3\] tests/\*\.py: 1 test, \d+ s elapsed, 3 of 4 done", starts[2])
    summary = next(x for x in lines if x.startswith("time by group"))
    # the slowest group first
    assert re.match(r"time by group \(setup \+ call \+ teardown\): tests/alpha \d+ s, ", summary)
    # the dots stay on lines of their own: the group lines are whole lines
    assert all(x.startswith("[") or set(x.split("[")[0].strip()) <= {"."} for x in lines[:6]), lines
