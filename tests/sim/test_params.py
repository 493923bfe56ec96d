"""Parameter files (sim_harness/params.py): what they set, what they refuse with one line, and the
targets that take them: python -m sim_harness --params, the eval's --params, blc-host --params (its
own C reader of the same lines, checked against this one) and the firmware build."""
import json
import os
import subprocess
import sys

import numpy as np
import pytest

from sim_harness import params as pm
from sim_harness.controller import ControllerError, find_blc

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
TYPED = os.path.join(ROOT, "tests", "run", "programs", "params.bl")   # a parameter of every kind


def _blc():
    try:
        return find_blc()
    except ControllerError:
        pytest.skip("blc is not installed")


@pytest.fixture(scope="module")
def typed():
    p = subprocess.run(_blc() + [TYPED, "--emit", "manifest"], capture_output=True, text=True, check=True)
    return json.loads(p.stdout)


GOOD = """# every kind of parameter
gain = -7            # i16
enabled = false
"table[2]" = 5
"g.kd" = 4
mode = "Mode.Fast"
half = -1.25
big = 18446744073709551615
"""

# (file text, what the one-line error says after `FILE:LINE: `)
BAD = [
    ("gain = 40000", "parameter `gain` is i16: 40000 is out of its range -32768..32767"),
    ("gain = 1.5", "parameter `gain` is i16: a whole number, not 1.5"),
    ('gain = "3"', "parameter `gain` is i16, not \"3\""),
    ("gian = 3", "program params has no parameter `gian` (did you mean `gain`?)"),
    ('mode = "Turbo"', "\"Turbo\" is not a value of parameter `mode` (enum Mode: Off=0 Slow=1 Fast=2)"),
    ("mode = 7", "7 is not a value of parameter `mode`"),
    ("enabled = 2", "parameter `enabled` is a bool: true or false, not 2"),
    ("half = 200.0", "parameter `half` is q8_8: 200.0 is out of its range -128..127.996"),
    ("big = -1", "parameter `big` is u64: -1 is out of its range 0..18446744073709551615"),
    ("gain = 0x10", "not `name = value`"),
    ("[gains]\nkp = 1", "not `name = value`"),
    ("table = [1, 2, 3, 4]", "not `name = value`"),
]


def test_a_file_sets_each_kind_and_leaves_the_rest(typed):
    v = pm.parse(GOOD, typed, "good.toml")
    assert v == {"gain": -7, "enabled": False, "table[2]": 5, "g.kd": 4, "mode": 2, "half": -1.25,
                 "big": 2 ** 64 - 1}
    from sim_harness.controller import struct_dtype
    buf = np.zeros(1, struct_dtype(typed["params"]["fields"], typed["params"]["size"]))
    buf["table"][0] = [10, 20, 30, 40]
    pm.apply(buf, typed, v)
    assert buf["gain"][0] == -7 and buf["enabled"][0] == 0 and list(buf["table"][0]) == [10, 20, 5, 40]
    assert buf["g"]["kd"][0] == 4 and buf["mode"][0] == 2 and buf["half"][0] == -320 and buf["big"][0] == 2 ** 64 - 1
    # dumps writes what parse reads back
    assert pm.parse(pm.dumps(v, typed, "round trip"), typed) == v


@pytest.mark.parametrize("text,msg", BAD, ids=[b[0].split("\n")[0] for b in BAD])
def test_refusals_are_one_line_with_the_place(typed, text, msg):
    with pytest.raises(pm.ParamsError) as e:
        pm.parse(text + "\n", typed, "bad.toml")
    s = str(e.value)
    assert "\n" not in s and s.startswith("bad.toml:") and msg in s, s


def test_sim_cli_runs_with_a_parameter_file_and_refuses_a_bad_one(tmp_path):
    _blc()
    f = tmp_path / "p.toml"
    f.write_text("swing = 100\n")
    out = {}
    for name, extra in (("default", []), ("file", ["--params", str(f)])):
        p = subprocess.run([sys.executable, "-m", "sim_harness", "--program", "controllers/tripod.bl", "--duration",
                            "3", "--no-progress", "--out", str(tmp_path / name), *extra], cwd=ROOT,
                           capture_output=True, text=True)
        assert p.returncode == 0, p.stderr
        out[name] = json.loads((tmp_path / name / "metrics.json").read_text())["metrics"]["forward_speed_cm_s"]
    # half the swing, about half the stride: the file reached the program
    assert out["file"] < 0.7 * out["default"], out
    f.write_text("swing = 100000\n")
    p = subprocess.run([sys.executable, "-m", "sim_harness", "--program", "controllers/tripod.bl", "--params", str(f),
                        "--out", str(tmp_path / "x")], cwd=ROOT, capture_output=True, text=True)
    assert p.returncode == 2 and "Traceback" not in p.stderr
    assert p.stderr.strip() == f"error: {f}:1: parameter `swing` is i16: 100000 is out of its range -32768..32767"


def test_eval_refuses_a_bad_parameter_file_in_one_line(tmp_path):
    _blc()
    f = tmp_path / "p.toml"
    f.write_text("step_len = 350\nstep_lenght = 300\n")
    p = subprocess.run([sys.executable, "-m", "sim_harness.eval", "--only", "flat", "--seeds", "1", "--params", str(f),
                        "--out", str(tmp_path / "eval.json")], cwd=ROOT, capture_output=True, text=True)
    assert p.returncode == 2 and "Traceback" not in p.stderr
    assert p.stderr.strip().splitlines()[-1] == (f"error: {f}:2: program walk has no parameter `step_lenght` "
                                                 "(did you mean `step_len`?)")


def test_set_params_hold_across_reset_clone_and_pickle():
    _blc()
    import pickle

    from sim_harness.controller import load_program
    c = load_program("controllers/tripod.bl")
    c.set_params({"swing": 120, "lift": 500})
    for d in (c, c.clone(), pickle.loads(pickle.dumps(c))):
        d.reset()                               # P_init puts the defaults back: the file's come after
        assert d.params()["swing"][0] == 120 and d.params()["lift"][0] == 500
    assert load_program("controllers/tripod.bl").params()["swing"][0] == 200


# --- blc-host's own reader ----------------------------------------------------------------------

@pytest.fixture(scope="module")
def typed_host(tmp_path_factory):
    _blc()
    import importlib.util
    spec = importlib.util.spec_from_file_location("blc_tools_build_target", os.path.join(ROOT, "tools",
                                                                                         "build_target.py"))
    bt = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bt)
    return bt.build_host(TYPED, str(tmp_path_factory.mktemp("typed_host")))


def test_blc_host_reads_the_file_as_python_does(typed, typed_host, tmp_path):
    f = tmp_path / "good.toml"
    f.write_text(GOOD)
    p = subprocess.run([typed_host, "--params", str(f), "--show-params"], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    shown = pm.parse(p.stdout, typed, "shown")       # every scalar, in the file format
    want = {"gain": 3, "enabled": True, "table[0]": 10, "table[1]": 20, "table[2]": 30, "table[3]": 40,
            "g.kp": 2, "g.kd": -1, "mode": 1, "half": 0.5, "big": 2 ** 64 - 1}     # the defaults
    want.update(pm.parse(GOOD, typed))
    assert shown == want


@pytest.mark.parametrize("text,msg", BAD + [("gain = 1\ngain = 2", "set twice")],
                         ids=[b[0].split("\n")[0] for b in BAD] + ["twice"])
def test_blc_host_refuses_what_python_refuses(typed, typed_host, tmp_path, text, msg):
    f = tmp_path / "bad.toml"
    f.write_text(text + "\n")
    p = subprocess.run([typed_host, "--params", str(f), "--show-params"], capture_output=True, text=True)
    assert p.returncode == 2 and p.stdout == ""
    err = p.stderr.strip()
    assert "\n" not in err and err.startswith(f"error: {f}:"), err
    if "twice" not in msg:
        with pytest.raises(pm.ParamsError):
            pm.parse(text + "\n", typed)
