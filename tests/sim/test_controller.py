"""Binding a C controller through its manifest (a hand-written fixture stands in for blc output)."""
import copy
import json
import os
import shutil

import numpy as np
import pytest

from sim_harness import metrics
from sim_harness.controller import CController, ControllerError, build_library, dtype_of, load_program
from sim_harness.loop import Episode, Scenario

HERE = os.path.dirname(os.path.abspath(__file__))
FX_C = os.path.join(HERE, "fixtures", "fx.c")


def fixture_manifest():
    with open(os.path.join(HERE, "fixtures", "fx.manifest.json")) as f:
        return json.load(f)


def fx(manifest=None):
    m = manifest or fixture_manifest()
    return CController(build_library(FX_C, m, runtime=False), m, name="fx")


def test_dtypes_follow_the_manifest_layout():
    m = fixture_manifest()
    c = fx(m)
    assert c.sdt.itemsize == m["sensors"]["size"] and c.adt.itemsize == m["actuators"]["size"]
    assert c.sdt.fields["belly"][1] == 14
    q = dtype_of({"kind": "fixed", "name": "q8_8", "storage": "i16", "frac_bits": 8, "size": 2, "align": 2})
    assert q == np.dtype("i2")


def test_library_is_cached_by_content():
    m = fixture_manifest()
    a = build_library(FX_C, m, runtime=False)
    mtime = os.path.getmtime(a)
    assert build_library(FX_C, m, runtime=False) == a and os.path.getmtime(a) == mtime


def test_c_controller_stands_then_lifts_leg_0():
    c = fx()
    ep = Episode(c)
    tr = ep.run(2.0)
    assert c.sensor_names == ["force_beta", "incline", "belly"]
    assert tr.feet[:90].all()                     # lift_at = 100 ticks
    assert not tr.feet[-20:, 0].any() and tr.feet[-20:, 1:].all()
    assert int(c.actuator("ticks")) == 200
    assert tr.beta[-1, 0] == 600
    assert metrics.compute(tr)["falls"] == 0


def test_params_are_live_and_instances_independent():
    a, b = fx(), fx()
    ea, eb = Episode(a), Episode(b)       # an episode starts with init: params at defaults
    b.params()["lift_at"] = 5
    ra, rb = ea.run(0.2), eb.run(0.2)
    assert (ra.beta[:, 0] == 0).all()
    assert (rb.beta[5:, 0] == 600).all()
    assert int(a.actuator("ticks")) == 20 and int(b.actuator("ticks")) == 20


def test_program_reading_a_sensor_the_robot_lacks_is_a_clear_error():
    m = fixture_manifest()
    m["sensors"]["fields"][1]["name"] = "sonar"
    with pytest.raises(ControllerError, match="reads sensor `sonar`, which the simulated Genghis II does not have"):
        fx(m)


def test_program_lacking_a_servo_actuator_is_a_clear_error():
    m = fixture_manifest()
    m["actuators"]["fields"][1]["name"] = "lift"
    with pytest.raises(ControllerError, match="lacks actuator `beta`"):
        fx(m)


def test_sensor_of_the_wrong_shape_is_a_clear_error():
    m = copy.deepcopy(fixture_manifest())
    m["sensors"]["fields"][0]["type"]["len"] = 4
    m["sensors"]["fields"][0]["type"]["size"] = 8
    with pytest.raises(ControllerError, match="sensor `force_beta` has shape \\[4\\]"):
        fx(m)


def test_missing_program_is_a_clear_error():
    with pytest.raises(ControllerError, match="program not found"):
        load_program("controllers/nope.bl")


def test_c_program_with_manifest_beside_it(tmp_path):
    shutil.copy(FX_C, tmp_path / "fx.c")
    shutil.copy(os.path.join(HERE, "fixtures", "fx.manifest.json"), tmp_path / "fx.manifest.json")
    c = load_program(str(tmp_path / "fx.c"))
    assert c.tick_hz == 100
