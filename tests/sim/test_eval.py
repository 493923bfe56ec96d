"""make eval, a small slice (2 runs of 20 s and a few short ones): the table's schema and held-out column, and measurements that a
lenient reading would pass (a foot against a hole's wall, a nose over a cliff's edge)."""
import json
import math

import mujoco
import numpy as np
import pytest

from sim_harness import eval as E
from sim_harness.controller import PyController
from sim_harness import pygaits
from sim_harness.loop import Episode, Scenario
from sim_harness.sensors import FOOT_FORCE

pytestmark = pytest.mark.skipif(not E.os.path.exists(E.PROGRAM), reason="controllers/walk.bl missing")

KEYS = {"experiment", "metric", "paper", "value", "sd", "n", "note", "seeds_heldout", "value_heldout",
        "sd_heldout", "n_heldout", "definition"}


def test_a_slice_of_the_eval_has_the_schema_and_a_held_out_column(tmp_path, capsys):
    out = tmp_path / "eval.json"
    assert E.main(["--seeds", "1", "--heldout", "1", "--only", "flat", "--workers", "1", "--out", str(out)]) == 0
    rows = json.loads(out.read_text())
    assert rows and all(KEYS <= set(r) for r in rows)
    by = {r["experiment"]: r for r in rows}
    flat = by["flat_speed"]
    assert flat["paper"] == 3 and flat["n"] == 1 and flat["n_heldout"] == 1
    assert flat["seeds_heldout"] == [E.HELDOUT_BASE]
    # the held-out seed is another robot and another noise: its figure is its own
    assert math.isfinite(flat["value"]) and math.isfinite(flat["value_heldout"])
    assert flat["value"] != flat["value_heldout"]
    d = flat["definition"]
    assert d.endswith(".") and d.count(". ") == 0 and "20 s" in d
    # legs stepping from the controller's own lights, the geometric figure beside it
    assert 0 < by["flat_stepping_legs"]["value"] < 6 and "stepping light" in by["flat_stepping_legs"]["definition"]
    assert "2 mm" in by["flat_stepping_legs_geometric"]["definition"]
    assert (tmp_path / "eval.png").stat().st_size > 10000
    table = capsys.readouterr().out
    assert "held-out" in table and "flat_speed" in table


def _posed(terrain, tp, dx=0.0, dz=0.0):
    ep = Episode(PyController(pygaits.stand, 100, []), Scenario(terrain, tp))
    m, d = ep.m, ep.d
    root = m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, "root")]
    d.qpos[root] += dx
    d.qpos[root + 2] += dz
    d.qvel[:] = 0.0
    mujoco.mj_forward(m, d)
    return ep, m, d


def test_a_foot_against_the_hole_wall_is_not_on_the_hole_floor():
    depth, size = 0.06, 0.12
    r = 0.008
    # the robot moved forward until leg 0's foot presses the hole's far wall, and down 4.5 cm: the
    # foot is inside the hole, below half its depth, its touch sensor reads contact
    ep, m, d = _posed("hole", dict(d=depth, leg=0, size=size), dx=size / 2 - r / 2, dz=-0.045)
    foot = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "foot0")
    site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "foot0")
    touch = d.sensordata[ep.sensors.adr_feet[0]]
    assert touch > FOOT_FORCE and d.site_xpos[site][2] < -depth / 2    # a lenient reading: "found the hole"
    on_floor, other = E.hole_support(m, d, foot, mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "floor"))
    assert on_floor == 0.0 and other > E.LOAD_N     # the wall carries it: not the hole's floor


def test_a_hole_the_foot_cannot_enter_is_not_a_success():
    base = dict(id="hole", kind="hole", terrain="hole", leg=1, x=(1, 0.02), cmd=(0, 0, 0), T=4.0, set="tune",
                seed=0, link="none")
    wide = E.run_job(dict(base, tp=dict(d=0.02, leg=1, size=0.12)))
    assert wide["floor_fraction"] > 0.9 and wide["floor_load_n"] > E.LOAD_N     # the foot is on the floor
    # 1.2 cm across: the 1.6 cm foot rests on the rim, whatever the leg does
    narrow = E.run_job(dict(base, tp=dict(d=0.02, leg=1, size=0.012)))
    assert not narrow["ok"] and narrow["floor_fraction"] == 0.0 and narrow["wall_load_n"] > E.LOAD_N


def test_a_hole_leg_that_lifts_its_neighbours_is_not_a_success(monkeypatch):
    # a Python stand with LM over a 1 cm hole, extended: at -15 degrees its foot is on the hole's floor
    # and every foot carries its share; at -25 degrees it carries 9.5 N of the robot's 15.3 and LF and
    # LR hang 1.5 mm over the ground, unloaded: within the 4 mm the rows once took for contact
    def run(b_hole):
        def fn(t, readings):
            b = np.zeros(6)
            b[1] = b_hole
            return np.zeros(6), b
        monkeypatch.setattr(E, "_controller", lambda: PyController(fn, 100, []))
        return E.run_job(dict(id="hole", kind="hole", terrain="hole", leg=1, x=(1, 0.01), cmd=(0, 0, 0), T=3.0,
                              set="tune", seed=0, link="none", tp=dict(d=0.01, leg=1, size=0.12)))
    fits = run(-150)
    assert fits["ok"] and fits["floor_fraction"] == 1.0 and fits["others_fraction"] == 1.0
    deep = run(-250)
    assert deep["floor_fraction"] == 1.0
    assert not deep["ok"] and deep["others_fraction"] == 0.0
    assert deep["others_near_fraction"] == 1.0     # the lenient reading: a success


def test_a_foot_hovering_over_its_surface_is_not_in_contact():
    # the standing rows (single_leg_obstacle, hole) ask for every foot on its surface and loaded
    # (section 6.1, issue 12): by position alone (within CONTACT_GAP) a foot 3 mm up passed
    ep, m, d = _posed("flat", {})
    for _ in range(100):          # 1 s standing: every foot on the floor, carrying its share
        ep.tick()
    floor = {mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "floor")}
    r = ep.spec.foot_radius
    near, contact = E.feet_in_contact(m, d, range(6), [floor] * 6, np.zeros(6), r)
    assert near.all() and contact.all()
    root = m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, "root")]
    d.qpos[root + 2] += 0.003     # the whole robot 3 mm up: no foot touches
    d.qvel[:] = 0.0
    mujoco.mj_forward(m, d)
    near, contact = E.feet_in_contact(m, d, range(6), [floor] * 6, np.zeros(6), r)
    assert near.all()             # the lenient reading: "all six feet within 4 mm of the floor"
    assert not contact.any()
    # the placed row's block foot counts only on the block: the same foot's load on the floor is not it
    ep, m, d = _posed("flat", {})
    for _ in range(100):
        ep.tick()
    other = {mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "floor") + 10**6}
    _near, contact = E.feet_in_contact(m, d, range(6), [other] + [floor] * 5, np.zeros(6), r)
    assert not contact[0] and contact[1:].all()


def test_the_edge_overhang_counts_the_body_and_every_leg():
    # the body's centre 10 cm short of a cliff's edge: its nose and the front hips are past it
    ep, m, d = _posed("step_down", dict(h=0.2, at=0.20), dx=0.10)
    ex, ey, a = ep.terrain.edge
    geoms = E._robot_geoms(m)
    o = dict(zip([m.geom(int(g)).name for g in geoms], E.overhang(m, d, geoms, (ex, ey), (math.cos(a), math.sin(a)))))
    x = d.xpos[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "torso")][0]
    assert abs(x - 0.10) < 0.005 and abs(o["torso"] - (x + 0.175 - 0.20)) < 0.002
    assert o["hiplink0"] > 0.03 and o["hiplink1"] < 0 and o["foot0"] > 0.03
    # at 40 degrees the body's corner reaches further than its centre line
    ep, m, d = _posed("step_down", dict(h=0.2, at=0.30, angle=40.0))
    ex, ey, a = ep.terrain.edge
    o = E.overhang(m, d, geoms, (ex, ey), (math.cos(a), math.sin(a)))
    c, s = math.cos(a), math.sin(a)
    assert abs(o[0] - (0.175 * c + 0.045 * s - 0.30 * c)) < 0.003


def test_the_curve_approach_meets_its_cliff():
    """The cliff rows measure what the robot does at an edge, so each approach must reach its edge. The curve
    (cmd_turn 25) had its edge 30 cm ahead like the others, and the circle it walks turned back short of it
    (tuning seed 0, flat ground: the body centre at most 10.1 cm ahead, its front 2.4 cm short of the line):
    three runs in four "passed" with cliff avoidance never firing. Walked on flat ground, as the eval runs
    it, the body's front now crosses the curve's edge line."""
    (at,) = [at for name, _a, turn, at in E.CLIFF_APPROACHES if name == "curve"]
    c, ep = E._episode(dict(terrain="flat", tp={}, seed=0, cmd=(100, 25, 0), id="cliff", set="tune"))
    tr = ep.run(10.0)
    assert tr.pos[:, 0].max() + 0.175 > at + 0.02


def test_a_step_counts_only_with_every_lower_step_crossed():
    def run(h, ok):
        return dict(x=h, max_x=0.55 if ok else 0.35, falls=0)
    assert E.step_max([run(0.04, True), run(0.06, True), run(0.08, False), run(0.10, True)]) == 6.0
    assert E.step_max([run(0.06, True), run(0.04, False), run(0.08, True)]) == 0.0   # 4 cm failed
    assert E.step_max([dict(run(0.04, True), falls=1)]) == 0.0                     # a fall is no crossing
    assert E.step_max([run(h / 100, True) for h in (4, 6, 8, 10, 12, 14)]) == 14.0


def test_the_10cm_rows_are_the_seeds_at_step_max_10cm_or_more():
    """step_up_10cm: issue 12's goal (10 cm in at least 90% of seeds) in its own terms, each seed by step_max
    (every lower step crossed too: seed 0 failed 4 cm and crossed 6, so 0; seed 1 crossed 10 cm but not 8, so 6)."""
    def run(seed, h, max_x, falls=0):
        return dict(id="step_up", set="tune", seed=seed, x=h, max_x=max_x, falls=falls)
    res = [run(0, 0.04, 0.46), run(0, 0.06, 0.53),                                   # 4 cm failed: 0
           run(1, 0.04, 0.60), run(1, 0.06, 0.55), run(1, 0.08, 0.45), run(1, 0.10, 0.52),  # 6
           run(2, 0.04, 0.60), run(2, 0.06, 0.58), run(2, 0.08, 0.51), run(2, 0.10, 0.55, falls=1),  # 8
           run(3, 0.04, 0.60), run(3, 0.06, 0.60), run(3, 0.08, 0.60), run(3, 0.10, 0.51)]  # 10
    by = {r["experiment"]: r for r in E.summarise(res)}
    assert by["step_up_max"]["value"] == round((0 + 6 + 8 + 10) / 4, 3)
    assert by["step_up_10cm"]["value"] == 0.25


def test_the_cliff_falls_row_counts_the_cliff_runs_that_fell():
    """cliff_falls: the fraction of cliff runs (every approach) with a fall, whatever else they did; a run that
    fell twice counts once, and no other set's falls count."""
    def run(seed, x, falls, id="cliff"):
        return dict(id=id, set="tune", seed=seed, x=x, falls=falls, met=True, away=True, touched_below=False,
                    body_over_cm=-1.0, hips_over_cm=-1.0, legs_over_cm=1.0, whiskers_over_cm=-1.0)
    res = [run(0, "0", 0), run(0, "20", 2), run(1, "40", 1), run(1, "curve", 0), run(2, "0", 0, id="slope")]
    by = {r["experiment"]: r for r in E.summarise(res)}
    assert by["cliff_falls"]["value"] == 0.5 and by["cliff_falls"]["n"] == 4 and by["cliff_falls"]["paper"] == 0
    # a run that fell is no pass of cliff_avoidance either
    assert by["cliff_avoidance"]["value"] == 0.5
