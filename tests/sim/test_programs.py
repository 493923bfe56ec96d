"""BL programs in controllers/, compiled by blc and run in the loop (skipped until blc exists)."""
import os

import numpy as np
import pytest

from sim_harness import metrics
from sim_harness.controller import ControllerError, find_blc, load_program
from sim_harness.loop import Episode, Scenario

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

try:
    find_blc()
    HAVE_BLC = True
except ControllerError:
    HAVE_BLC = False

pytestmark = pytest.mark.skipif(not HAVE_BLC, reason="blc is not installed yet")


def prog(name):
    return load_program(os.path.join(ROOT, "controllers", name))


def test_stand_bl_stands():
    c = prog("stand.bl")
    assert c.tick_hz == 100
    tr = Episode(c).run(2.0)
    m = metrics.compute(tr)
    assert tr.pos[-1, 2] == pytest.approx(0.099, abs=0.003)
    assert m["max_tilt_deg"] < 1.0 and abs(m["distance_forward_cm"]) < 0.5
    assert tr.feet[-50:].all() and (tr.alpha == 0).all() and (tr.beta == 0).all()


def test_tripod_bl_walks_with_a_tripod_gait():
    tr = Episode(prog("tripod.bl")).run(6.0)
    m = metrics.compute(tr)
    assert 4.0 < m["forward_speed_cm_s"] < 10.0, m
    assert 2.6 < m["mean_legs_in_swing"] < 3.4, m
    assert m["falls"] == 0 and abs(m["heading_deg"]) < 10
    # legs 0, 2, 4 swing together, out of phase with 1, 3, 5
    sw = ~tr.feet[100:]
    assert (sw[:, 0] == sw[:, 2]).mean() > 0.9 and (sw[:, 0] != sw[:, 1]).mean() > 0.8


def test_tripod_bl_is_deterministic_and_instances_are_independent():
    sc = Scenario("rough", {"h": 0.015}, seed=2, noise=1.0, latency_ms=20)
    a, b = prog("tripod.bl"), prog("tripod.bl")
    ea, eb = Episode(a, sc), Episode(b, sc)
    ra, rb = ea.run(1.0), eb.run(1.0)        # two controllers alive in one process
    assert np.array_equal(ra.pos, rb.pos) and np.array_equal(ra.alpha, rb.alpha)


def test_params_of_a_bl_program_are_live():
    c = prog("tripod.bl")
    ep = Episode(c)
    c.params()["swing"] = 0
    tr = ep.run(1.0)
    assert (tr.alpha == 0).all() and tr.beta.max() > 500
