"""metrics.py: legs in swing by geometry (a foot more than SWING_GAP above the terrain under it)."""
import types

import mujoco
import numpy as np

from sim_harness import metrics, pygaits
from sim_harness.controller import PyController
from sim_harness.loop import Episode, Scenario, foot_gaps


def test_foot_gaps_measure_clearance_over_the_terrain_below():
    ep = Episode(PyController(pygaits.stand, 100, []), Scenario("obstacle", {"h": 0.03, "leg": 0, "ahead": 0.0, "size": 0.06}))
    m, d = ep.m, ep.d
    mujoco.mj_forward(m, d)
    fx, fy = ep.spec.foot_xy(0)
    r = ep.spec.foot_radius
    # two feet over open floor, one over the 3 cm block: one resting, one 1 cm up, one 1 cm above the block
    xyz = np.zeros((1, 6, 3))
    xyz[0, :, 2] = r
    xyz[0, 1] = (0.0, 0.10, r + 0.01)
    xyz[0, 0] = (fx + 0.03, fy, 0.03 + r + 0.01)
    touching = np.zeros((1, 6), bool)
    touching[0, 5] = True
    g = foot_gaps(m, d, xyz, touching, r)
    assert abs(g[0, 1] - 0.01) < 1e-6
    assert abs(g[0, 0] - 0.01) < 1e-6            # over the block, not the floor
    assert g[0, 2] < 1e-6 and g[0, 5] == 0.0     # resting without contact force, touching


def test_a_resting_unloaded_foot_is_stance():
    n = 10
    feet = np.zeros((n, 6), bool)                 # no touch sensor reads contact ...
    gap = np.zeros((n, 6))
    gap[:, :2] = 0.02                             # ... but only two feet are off the ground
    tr = types.SimpleNamespace(feet=feet, foot_gap=gap)
    assert metrics.in_swing(tr).sum(axis=1).tolist() == [2] * n
    assert (metrics.in_swing(types.SimpleNamespace(feet=feet)) == ~feet).all()   # no heights: by touch
