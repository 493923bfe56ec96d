"""python -m sim_harness.tune: a tiny search (very short episodes) writes a parameter file that the
harness takes back, with the best on the tuning seeds and both on the held-out seeds reported."""
import json
import os
import subprocess
import sys

import pytest

from sim_harness import params as pm
from sim_harness.controller import ControllerError, find_blc

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def _tune(*args):
    return subprocess.run([sys.executable, "-m", "sim_harness.tune", "--program", "controllers/walk.bl", *args],
                          cwd=ROOT, capture_output=True, text=True, timeout=600)


@pytest.fixture(autouse=True)
def _need():
    try:
        find_blc()
    except ControllerError:
        pytest.skip("blc is not installed")
    pytest.importorskip("optuna", reason="optuna is not installed (pip install -e '.[sim]')")


def test_a_tiny_search_writes_a_parameter_file(tmp_path):
    space = tmp_path / "space.toml"
    space.write_text("[step_len]\nlow = 250\nhigh = 450\nstep = 10\n\n[lift_rate]\nlow = 10\nhigh = 20\n")
    out = tmp_path / "best.toml"
    # the fork pool: no Ray to start for nine 1 s episodes (that Ray and the pool give the same
    # figures is tests/sim/test_engine.py's)
    p = _tune("--space", str(space), "--trials", "3", "--batch", "3", "--duration", "1.0", "--seeds", "0",
              "--held-out", "7", "--workers", "2", "--engine", "pool", "--out", str(out))
    assert p.returncode == 0, p.stderr[-3000:]
    s = json.loads((tmp_path / "best.json").read_text())
    assert s["episodes"] == 3 * 3 * 1 and s["defaults"] == {"step_len": 350, "lift_rate": 14}
    assert set(s["best"]) == {"step_len", "lift_rate"}
    assert 250 <= s["best"]["step_len"] <= 450 and s["best"]["step_len"] % 10 == 0
    # the best on the tuning seeds is at least the defaults' (they are the first trial)
    assert s["tuning"]["best"]["score"] >= s["tuning"]["defaults"]["score"]
    for k in ("defaults", "best"):
        # the runs ran and moved the robot forward (1 s episodes: walk.bl is still starting its gait)
        assert s["held_out"][k]["runs"] == 3 and s["held_out"][k]["flat_cm_s"] > 0.0
    # the file is a parameter file every target reads; its values are the best
    from sim_harness.controller import load_program
    c = load_program("controllers/walk.bl")
    assert pm.load(str(out), c.manifest) == s["best"]
    assert "held-out: best" in p.stdout and "tuning: defaults" in p.stdout


@pytest.mark.parametrize("text,msg", [
    ("[step_lenn]\nlow = 1\nhigh = 2\n", "program walk has no parameter `step_lenn`"),
    ("[step_len]\nlow = 5\nhigh = 1\n", "[step_len]: low 5 is not below high 1"),
    ("[contact_shift]\nlow = 0\nhigh = 300\n", "[contact_shift]: parameter `contact_shift` is u8: 300 is out of its range"),
    ("[step_len]\nlow = 1\n", "[step_len]: needs low and high"),
    ("step_len = 3\n", "`step_len` must be a table"),
])
def test_a_bad_space_is_one_line(tmp_path, text, msg, capsys, monkeypatch):
    from sim_harness import eval as ev
    from sim_harness import tune
    monkeypatch.setattr(ev, "PROGRAM", ev.PROGRAM)      # tune.main sets both
    monkeypatch.setattr(ev, "_CTRL", ev._CTRL)
    space = tmp_path / "space.toml"
    space.write_text(text)
    assert tune.main(["--program", "controllers/walk.bl", "--space", str(space), "--trials", "1"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: ") and "\n" not in err and msg in err, err
