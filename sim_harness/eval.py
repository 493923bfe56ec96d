"""make eval: the paper's section 6 experiments on controllers/walk.bl, over tuning seeds and a
held-out set of seeds that nothing is tuned on (sim_harness/README.md says what each row runs)."""
from __future__ import annotations

import argparse
import json
import math
import os
import sys

import mujoco
import numpy as np

from .model import LEG_NAMES

PROGRAM = "controllers/walk.bl"
NOISE = 1.0          # the default sensor noise profile: the paper's "imperfect force sensors"
LINK = "paper"       # the serial line between the robot and the PC, as the paper ran it (2.2)
HELDOUT_BASE = 1000  # held-out seeds are 1000, 1001, ...: walk.bl's parameters are never chosen on them
_CTRL = None

# Seeds per group of rows, (tuning, held-out): what fits `make eval` in about 10 minutes on 2 cores.
# --seeds N / --heldout N set every group to N.
GROUPS = {
    "placed": (6, 3), "hole": (6, 3), "mg": (12, 6), "turn": (24, 12), "flat": (24, 12),
    "gaits": (12, 6), "fields": (12, 6), "steps": (8, 4), "wall": (12, 6), "cliff": (8, 4),
    "rough": (12, 6), "slopes": (6, 3), "faults": (6, 3), "fault_legs": (8, 4),
}

# The controller's own lights the eval records each tick (what the 1997 robot could log).
LIGHTS = ("stepping",)

PLACED_H = (0.02, 0.04, 0.06, 0.08, 0.10, 0.12)
HOLE_D = (0.02, 0.04, 0.06, 0.08, 0.10, 0.12, 0.14)
STEP_H = (0.04, 0.06, 0.08, 0.10, 0.12, 0.14)
CLIFF_H = 0.20
# name, edge angle, cmd_turn, how far ahead of the body centre the edge is (m). On the curve the edge is nearer:
# at 0.30 the circle cmd_turn 25 walks stays short of it (flat ground, 15 s, seeds 0-3: the body centre at most
# 10.1, 7.7, 7.8, 20.1 cm ahead, and 12.5 puts the body's front on the edge line), so three runs in four
# passed without cliff avoidance ever firing; at 0.20 the body's front is 2.5 cm from the edge at the start
CLIFF_APPROACHES = (("0", 0.0, 0, 0.30), ("20", 20.0, 0, 0.30), ("40", 40.0, 0, 0.30), ("curve", 0.0, 25, 0.20))
SLOPES = (-30, -20, -10, 10, 20, 30)
# The robot's faults (faults.py), each on flat ground, tripod, 20 s: name -> Faults(**kw)
FAULTS = (
    ("frozen_alpha_LM", dict(frozen_servo=((1, "alpha"),))),
    ("frozen_beta_LM", dict(frozen_servo=((1, "beta"),))),
    ("limp_LM", dict(limp_servo=((1, "both"),))),
    ("weak_servos_0_5", dict(weak_servo=0.5)),
    ("payload_0_5kg", dict(payload_kg=0.5)),
    ("payload_1kg", dict(payload_kg=1.0)),                   # issue 12: an added kilogram neither speeds nor breaks it
    ("friction_0_5", dict(friction=0.5)),
    ("latency_100ms", dict(extra_latency_ms=100.0)),
)
# Why a fault row's figure falls short of its goal, where that was measured
FAULT_NOTES = {
    "payload_1kg": (
        "Short of 1 by the servos' strength, not the contact thresholds: the robot and 1 kg (2.56 kg) on a tripod "
        "load each stance leg's beta servo with 8.4 N at the 6.7 cm lever of the height balance's 10 degrees, "
        "0.56 N m, past the S3003's 0.40 N m stall (model.py). Flat, seeds 0-3 (tools/walk_payload.py): the beta "
        "servos at their stall on 69-79% of stance ticks (bare 23-31%), the body sunk from 10 to 3.7-5.5 cm, "
        "speed 3.04 cm/s against 4.98 (0.61). With twice the stall torque (a diagnostic, not the model) 1 kg "
        "walks 1.37 times the bare robot's speed, 1.32 without LoadScale's scaling (load_max 256); at the model's torque 0.62 without it, "
        "0.59 with it (seeds 0-1). Standing taller (height_target 0 or -60, seeds 0-1) shortens the lever but "
        "slows the gait more: 2.71 and 1.09 cm/s."),
}
# Issue 12's goal, "any one force sensor stuck or dead, or any one leg frozen": each of the three on
# each leg in turn (group fault_legs), name -> Faults(**kw) for a leg
FAULT_KINDS = (
    ("stuck_force", lambda leg: dict(stuck_force=((leg, 300),))),    # reads a stance leg's load whatever it carries
    ("dead_force", lambda leg: dict(dead_force=(leg,))),             # reads 0: never loaded
    ("frozen", lambda leg: dict(frozen_servo=((leg, "both"),))),     # both servos hold where they are
)
FAULT_LEGS = tuple((f"{kind}_{LEG_NAMES[leg]}", kind, make(leg)) for kind, make in FAULT_KINDS for leg in range(6))
FIELD_FILL = 0.6     # fraction of the field's area under blocks (random, overlapping)
# the field's half width and reach ahead, m: wider and longer than the robot's widest wander in 30 s (0.45 and
# 1.6 let a foot off its side on 16% / 31% of the 1.5 cm runs of tuning seeds 8 / 11: the body 41 / 50 cm aside)
FIELD_WIDTH = 0.8
FIELD_EXTENT = 2.0

BLOCK = 0.12        # the placed block's side, m
BLOCK_IN = 0.03     # how far it reaches inside the foot, m
CONTACT_GAP = 0.004  # m: a foot this close to its surface is in contact
HOLD_S = 2.0        # the last seconds of a standing run, over which its condition must hold
HOLD_FRACTION = 0.9  # ... on this fraction of ticks
LOAD_N = 0.5        # N: a foot carrying this much (a fifth of an even sixth of the weight) is loaded
STUCK_CM = 10.0     # a run that walked less than this is stuck
CLIFF_BACK = 0.05   # m: backed away this far from its closest approach to the edge ...
CLIFF_TURN = 75.0   # ... or turned this far from the edge's normal (degrees): it avoided the cliff
CLIFF_MET = 0.10    # m: a run whose body front never came this close to the edge did not meet it


def _controller():
    global _CTRL
    if _CTRL is None:
        from .controller import load_program
        _CTRL = load_program(PROGRAM)
    return _CTRL.clone()


def _scenario(job: dict, terrain=None, tp=None, cmd=None):
    """The job's Scenario: the eval's noise and serial link, the job's faults."""
    from .faults import Faults
    from .loop import Scenario
    return Scenario(terrain or job["terrain"], dict(tp if tp is not None else job.get("tp", {})), job["seed"],
                    NOISE, commands=tuple(cmd if cmd is not None else job.get("cmd", (100, 0, 0))),
                    faults=Faults(**job.get("faults", {})), link=job.get("link", LINK))


class Probe:
    """The controller, seen through: each tick it also records the controller's own lights (its
    debug actuators) and runs the eval's watchers on the physics (ground truth, for the eval only)."""

    def __init__(self, c, lights=LIGHTS):
        self.c = c
        self.lights = [n for n in lights if n in getattr(c, "extra_actuators", ())]
        self.rec = {n: [] for n in self.lights}
        self.hooks = []

    def __getattr__(self, k):
        return getattr(self.c, k)

    def tick_vec(self, analog, switches):
        out = self.c.tick_vec(analog, switches)
        for n in self.lights:
            self.rec[n].append(np.array(self.c.actuators[n][0]))
        for h in self.hooks:
            h()
        return out

    def light(self, name) -> np.ndarray:
        return np.array(self.rec[name])


def _episode(job: dict, sc=None):
    """A fresh controller behind a Probe and an Episode of the job's scenario, with the job's
    parameters set (after the Episode: P_init puts every parameter back to its default)."""
    from .loop import Episode
    c = _controller()
    p = Probe(c)
    ep = Episode(p, sc or _scenario(job))
    for k, v in job.get("params", {}).items():
        c.params()[k] = v
    return p, ep


def _fallen(ep) -> bool:
    from . import metrics
    return bool(metrics.up_z(ep.sensors.truth(ep.d)["quat"][None, :])[0] < math.cos(math.radians(metrics.FALL_TILT_DEG)))


def _gid(m, name) -> int:
    return mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, name)


def contact_forces(m, d, geom: int) -> list:
    """(other geom, normal force N, contact z) for each contact of `geom` now."""
    out = []
    f6 = np.zeros(6)
    n = d.ncon
    if not n:
        return out
    g = d.contact.geom[:n]
    for i in np.flatnonzero((g == geom).any(axis=1)):
        mujoco.mj_contactForce(m, d, int(i), f6)
        other = int(g[i, 1] if g[i, 0] == geom else g[i, 0])
        out.append((other, float(abs(f6[0])), float(d.contact.pos[i, 2])))
    return out


def hole_support(m, d, foot: int, floor: int) -> tuple:
    """(load on the hole's floor N, load on anything else N) of one foot: the floor of the hole is
    the plane `floor` geom; the ground around it (whose sides are the hole's walls) is anything else."""
    on_floor = other = 0.0
    for g, f, _z in contact_forces(m, d, foot):
        if g == floor:
            on_floor += f
        else:
            other += f
    return on_floor, other


def feet_supported(m, d, feet: list, surfaces: list) -> np.ndarray:
    """Per foot, whether it is loaded on its own surface: the normal force of its contacts with the
    geoms of `surfaces[i]` (a set of geom ids) at least LOAD_N."""
    out = np.zeros(len(feet), bool)
    for k, (foot, surf) in enumerate(zip(feet, surfaces)):
        out[k] = sum(f for g, f, _z in contact_forces(m, d, foot) if g in surf) >= LOAD_N
    return out


def feet_in_contact(m, d, legs: list, surfaces: list, heights, rest: float) -> tuple:
    """The standing rows' contact, per foot of `legs` (section 6.1: "maintain ground contact with all
    legs"; issue 12: "foot on the floor, loaded"): (near, contact). near: the foot's centre within
    CONTACT_GAP of its surface (at `heights[k]`, `rest` being a resting foot's centre height); contact:
    near and loaded on that surface (`feet_supported`). By position alone a foot hovering 3 mm above
    its surface, or resting on it while the other legs carry the body, was in contact."""
    sites = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, f"foot{i}") for i in legs]
    feet = [_gid(m, f"foot{i}") for i in legs]
    near = np.abs(d.site_xpos[sites, 2] - rest - np.asarray(heights, float)) <= CONTACT_GAP
    return near, near & feet_supported(m, d, feet, surfaces)


def placed(job: dict) -> dict:
    """Section 6.1's standing test: one leg placed over an obstacle, the robot compensates and
    keeps ground contact with all six legs. The robot stands (no command); a block of height h is
    slid under one foot and the robot is set down on it with that foot, the other five in the air h
    above the floor (as if put down by hand). Success when, over the last HOLD_S seconds, the foot
    stays on top of the block and all six feet keep contact, on at least 90% of ticks, without a fall:
    each foot within CONTACT_GAP of its surface and loaded on it (at least LOAD_N on the block for
    that foot, on the floor for the other five: `feet_supported`). `position_fraction` is the same
    by position alone (the lenient reading this row once used: a foot hovering 3 mm up passed)."""
    leg, h = job["leg"], job["tp"]["h"]
    # the block starts out of the way (far ahead) and is moved under the foot once the robot stands
    sc = _scenario(job, "obstacle", dict(h=h, leg=leg, ahead=0.40, size=BLOCK), (0, 0, 0))
    c, ep = _episode(job, sc)
    m, d = ep.m, ep.d
    # the block is moved at run time: collide it by its current pose (no precomputed static tree)
    m.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_MIDPHASE)
    site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, f"foot{leg}")
    block = _gid(m, "obstacle")
    surfaces = [{block} if i == leg else {_gid(m, "floor")} for i in range(6)]
    root = m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, "root")]
    mujoco.mj_forward(m, d)
    sites = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, f"foot{i}") for i in range(6)]
    rest = float(np.mean(d.site_xpos[sites, 2]))    # a standing foot's centre height: its radius
    surface = np.zeros(6)
    surface[leg] = h
    fx, fy = d.site_xpos[site][0], d.site_xpos[site][1]
    # a leg's lift swings its foot outwards (beta turns about the body's long axis) and the body
    # shifts as the others extend: the block reaches from BLOCK_IN inside the foot to well outside it
    out = 1.0 if fy > 0 else -1.0
    m.geom_pos[block] = (fx, fy + out * (BLOCK / 2 - BLOCK_IN), h / 2)
    d.qpos[root + 2] += h + 0.002         # the robot lifted by h and set down with that foot on the block
    d.qvel[:] = 0.0
    mujoco.mj_forward(m, d)
    hold = int(HOLD_S * 100)
    rows = []      # per tick: all six within CONTACT_GAP, and each foot loaded on its surface

    def watch():
        near, contact = feet_in_contact(m, d, range(6), surfaces, surface, rest)
        rows.append((bool(near.all()), bool(contact.all()), *contact))
    c.hooks.append(watch)
    ep.run(job["T"])
    R = np.array(rows[-hold:], dtype=bool) if rows else np.zeros((0, 8), bool)
    fallen = _fallen(ep)
    frac = float(R[:, 1].mean()) if len(R) else 0.0
    return {"id": job["id"], "set": job["set"], "seed": job["seed"], "x": job.get("x"),
            "ok": frac >= HOLD_FRACTION and not fallen, "contact_fraction": frac,
            "position_fraction": float(R[:, 0].mean()) if len(R) else 0.0,
            "loaded_fraction": [float(x) for x in R[:, 2:].mean(axis=0)] if len(R) else [0.0] * 6,
            "fallen": fallen, "final_x": float(ep.sensors.truth(d)["pos"][0])}


def hole(job: dict) -> dict:
    """Section 6.1's holes: the robot stands (no command) with one foot over a square hole of depth
    d. The leg finds a supporting surface when its foot is on the hole's floor and loaded (at least
    LOAD_N on the floor; a touch of the hole's wall or rim is not support) while the other five feet
    keep contact (within CONTACT_GAP of the ground and loaded on it, at least LOAD_N each:
    `feet_supported`), on at least 90% of the last HOLD_S seconds' ticks, without a fall.
    `others_near_fraction` is the other five by position alone (the lenient reading this row once used)."""
    leg = job["leg"]
    c, ep = _episode(job)
    m, d = ep.m, ep.d
    foot, floor = _gid(m, f"foot{leg}"), _gid(m, "floor")
    others = [i for i in range(6) if i != leg]
    ground = {_gid(m, n) for n in ("ground_back", "ground_front", "ground_left", "ground_right")}
    rest = ep.spec.foot_radius
    rows = []      # per tick: floor load, other load, the other five in contact and loaded, ... near

    def watch():
        fl, ot = hole_support(m, d, foot, floor)
        near, contact = feet_in_contact(m, d, others, [ground] * 5, np.zeros(5), rest)
        rows.append((fl, ot, bool(contact.all()), bool(near.all())))
    c.hooks.append(watch)
    ep.run(job["T"])
    hold = int(HOLD_S * 100)
    R = np.array(rows[-hold:]) if rows else np.zeros((0, 4))
    good = (R[:, 0] >= LOAD_N) & (R[:, 2] > 0) if len(R) else np.zeros(0, bool)
    fallen = _fallen(ep)
    frac = float(good.mean()) if len(good) else 0.0
    return {"id": job["id"], "set": job["set"], "seed": job["seed"], "x": job.get("x"),
            "ok": frac >= HOLD_FRACTION and not fallen, "support_fraction": frac,
            "floor_fraction": float((R[:, 0] >= LOAD_N).mean()) if len(R) else 0.0,
            "floor_load_n": float(R[:, 0].mean()) if len(R) else 0.0,
            "wall_load_n": float(R[:, 1].mean()) if len(R) else 0.0,
            "others_fraction": float(R[:, 2].mean()) if len(R) else 0.0,
            "others_near_fraction": float(R[:, 3].mean()) if len(R) else 0.0, "fallen": fallen,
            "final_x": float(ep.sensors.truth(d)["pos"][0])}


def _robot_geoms(m) -> np.ndarray:
    torso = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "torso")
    return np.flatnonzero(m.body_rootid[m.geom_bodyid] == torso)


def overhang(m, d, geoms: np.ndarray, p0, nrm) -> np.ndarray:
    """How far each geom reaches past a vertical edge (m; negative: short of it): the edge passes
    through p0 (x, y) with outward horizontal normal nrm."""
    n3 = np.array([nrm[0], nrm[1], 0.0])
    c = d.geom_xpos[geoms] @ n3 - float(np.dot(p0, nrm))
    R = d.geom_xmat[geoms].reshape(-1, 3, 3)
    local = np.abs(np.einsum("gij,i->gj", R, n3))      # the normal in each geom's frame
    size, typ = m.geom_size[geoms], m.geom_type[geoms]
    ext = np.where(typ == mujoco.mjtGeom.mjGEOM_BOX, (local * size).sum(axis=1),
                   np.where(typ == mujoco.mjtGeom.mjGEOM_CAPSULE, local[:, 2] * size[:, 1] + size[:, 0],
                            size[:, 0]))
    return c + ext


def _cliff_watch(c, ep, rec):
    """Per tick at a cliff: how far the body, the hips, the rest of the legs and the whiskers reach
    past the edge, and whether any part of the robot touches below the edge's top (its face or the
    floor under it)."""
    m, d = ep.m, ep.d
    ex, ey, a = ep.terrain.edge
    nrm, p0 = (math.cos(a), math.sin(a)), (ex, ey)
    geoms = _robot_geoms(m)
    names = [m.geom(int(g)).name for g in geoms]
    part = np.array([0 if n == "torso" else 1 if n.startswith("hiplink") else 3 if n.startswith("whisker") else 2
                     for n in names])
    robot = np.zeros(m.ngeom, bool)
    robot[geoms] = True
    floor, platform = _gid(m, "floor"), _gid(m, "platform")

    def watch():
        o = overhang(m, d, geoms, p0, nrm)
        below = False
        n = d.ncon
        if n:
            g = d.contact.geom[:n]
            z = d.contact.pos[:n, 2]
            rg = robot[g].any(axis=1)
            below = bool((rg & ((g == floor).any(axis=1) | ((g == platform).any(axis=1) & (z < -0.01)))).any())
        rec.append([o[part == k].max() for k in range(4)] + [float(below)])
    c.hooks.append(watch)


def _field_watch(c, ep, rec):
    """Per tick in a field: which legs (foot, shank or hip link) touch a block."""
    m, d = ep.m, ep.d
    leg_of = np.full(m.ngeom, -1)
    for i in range(6):
        for part in ("foot", "shank", "hiplink"):
            leg_of[_gid(m, f"{part}{i}")] = i
    rock = np.array([m.geom(k).name.startswith("rock") for k in range(m.ngeom)])

    def watch():
        t = np.zeros(6, bool)
        n = d.ncon
        if n:
            g = d.contact.geom[:n]
            r = rock[g]
            sel = r.any(axis=1)
            if sel.any():
                gs = g[sel]
                legs = np.where(r[sel, 0], leg_of[gs[:, 1]], leg_of[gs[:, 0]])
                t[legs[legs >= 0]] = True
        rec.append(t)
    c.hooks.append(watch)


def step_meets(stepping: np.ndarray, touch: np.ndarray, after: int = 10) -> tuple:
    """(steps, steps that met a block): a step is a run of the leg's stepping light; it met a block
    when the leg touched one while stepping or within `after` ticks of landing."""
    n, meet = 0, 0
    for leg in range(stepping.shape[1]):
        f = np.concatenate([[False], stepping[:, leg].astype(bool), [False]]).astype(np.int8)
        dd = np.diff(f)
        for s, e in zip(np.flatnonzero(dd == 1), np.flatnonzero(dd == -1)):
            n += 1
            meet += bool(touch[s:e + after, leg].any())
    return n, meet


def step_max(runs: list) -> float:
    """One seed's step runs (up or down, 4..14 cm): the highest step (cm) crossed, the body centre 20 cm past
    the edge 30 cm ahead with no fall, with every lower step crossed too. (The highest crossed alone counted a
    seed that failed at 4 cm and crossed 10 by chance as 10, against the row's own "0 when 4 cm fails".)"""
    best = 0.0
    for r in sorted(runs, key=lambda r: r["x"]):
        if not (r["max_x"] > 0.30 + 0.20 and r["falls"] == 0):
            break
        best = round(r["x"] * 100, 2)
    return best


def traced(job: dict) -> dict:
    """A run through Episode.run, for the harness's metrics (speed, legs in swing, falls), the
    controller's stepping light, and the job's watcher (a cliff's edge, a field's blocks)."""
    from . import metrics
    c, ep = _episode(job)
    watch = job.get("watch")
    rec = []
    if watch == "cliff":
        _cliff_watch(c, ep, rec)
    elif watch == "field":
        _field_watch(c, ep, rec)
    tr = ep.run(job["T"])
    mt = metrics.compute(tr)
    stepping = c.light("stepping") if "stepping" in c.lights else None
    if stepping is not None and len(stepping):
        mt["mean_legs_stepping"] = round(float(stepping.sum(axis=1).mean()), 3)
    if job.get("gait_png"):
        from . import plots
        plots.gait_diagram(tr, job["gait_png"], window=10.0, stepping=stepping,
                           title=f"walk.bl on flat ground (seed {job['seed']}, noise {NOISE:g}): its stepping "
                                 f"lights (dark), mean {mt.get('mean_legs_stepping', float('nan')):.2f} legs; "
                                 f"feet > 2 mm up (light), mean {mt['mean_legs_in_swing']:.2f}; compare Fig. 6")
    x = tr.pos[:, 0]
    mt.update(id=job["id"], set=job["set"], seed=job["seed"], x=job.get("x"), final_x=float(x[-1]),
              max_x=float(x.max()))
    if watch == "cliff":
        R = np.array(rec)
        ex, ey, a = ep.terrain.edge
        nrm = np.array([math.cos(a), math.sin(a)])
        dist = (tr.pos[:, :2] - (ex, ey)) @ nrm          # the body centre's signed distance past the edge
        k = int(np.argmax(dist))
        yaw = metrics.yaw_of(tr.quat)
        off = np.degrees(np.arccos(np.clip(np.cos(yaw) * nrm[0] + np.sin(yaw) * nrm[1], -1, 1)))
        away = bool(((dist[k:] <= dist[k] - CLIFF_BACK) | (off[k:] >= CLIFF_TURN)).any())
        mt.update(body_over_cm=round(float(R[:, 0].max()) * 100, 2), hips_over_cm=round(float(R[:, 1].max()) * 100, 2),
                  legs_over_cm=round(float(R[:, 2].max()) * 100, 2),
                  whiskers_over_cm=round(float(R[:, 3].max()) * 100, 2), touched_below=bool(R[:, 4].any()),
                  met=bool(R[:, 0].max() > -CLIFF_MET), away=away)
    if watch == "field" and stepping is not None:
        n, meet = step_meets(stepping, np.array(rec))
        mt.update(steps=n, steps_meeting=meet)
    return mt


def run_job(job):
    if job["kind"] == "placed":
        return placed(job)
    if job["kind"] == "hole":
        return hole(job)
    return traced(job)


def seeds_of(group: str, n_tune=None, n_held=None) -> list:
    """(set, seed) pairs of one group: tuning seeds 0.., held-out seeds HELDOUT_BASE.."""
    t, h = GROUPS[group]
    t = t if n_tune is None else n_tune
    h = h if n_held is None else n_held
    return [("tune", s) for s in range(t)] + [("held", HELDOUT_BASE + s) for s in range(h)]


def jobs(n_tune=None, n_held=None, gait_png: str = "out/eval_gait_flat.png") -> list:
    J = []

    def add(group, **kw):
        for st, s in seeds_of(group, n_tune, n_held):
            j = dict(kw, group=group, set=st, seed=s)
            if callable(kw.get("gait_png")):
                j["gait_png"] = kw["gait_png"](st, s)
            J.append(j)

    for leg in range(6):
        for h in PLACED_H:
            add("placed", id="single_leg_obstacle", kind="placed", leg=leg, x=(leg, h), tp=dict(h=h, leg=leg), T=5.0)
        for dd in HOLE_D:
            add("hole", id="hole", kind="hole", terrain="hole", leg=leg, x=(leg, dd),
                tp=dict(d=dd, leg=leg, size=0.12), cmd=(0, 0, 0), T=6.0)
    add("mg", id="mg_tripod", kind="traced", terrain="flat", params=dict(mg_only=1), T=10.0)
    add("mg", id="mg_slow", kind="traced", terrain="flat", params=dict(mg_only=1), cmd=(100, 0, 2), T=15.0)
    add("mg", id="mg_backward", kind="traced", terrain="flat", params=dict(mg_only=1), cmd=(-100, 0, 0), T=10.0)
    add("turn", id="turn_in_place", kind="traced", terrain="flat", cmd=(0, 100, 0), T=10.0)
    first = (lambda st, s: gait_png if (st, s) == ("tune", 0) else None)
    add("flat", id="flat", kind="traced", terrain="flat", T=20.0, gait_png=first)
    add("gaits", id="gait_ripple", kind="traced", terrain="flat", cmd=(100, 0, 1), T=20.0)
    add("gaits", id="gait_slow", kind="traced", terrain="flat", cmd=(100, 0, 2), T=20.0)
    add("gaits", id="backward", kind="traced", terrain="flat", cmd=(-100, 0, 0), T=20.0)
    for name, h in (("field_1_5", 0.015), ("field_5", 0.05)):
        add("fields", id=name, kind="traced", terrain="field", watch="field",
            tp=dict(h=h, fill=FIELD_FILL, hmin=1.0, width=FIELD_WIDTH, extent=FIELD_EXTENT), T=30.0)
    for h in STEP_H:
        add("steps", id="step_up", kind="traced", terrain="step_up", tp=dict(h=h, at=0.30), x=h, T=20.0)
        add("steps", id="step_down", kind="traced", terrain="step_down", tp=dict(h=h, at=0.30), x=h, T=20.0)
    for st, s in seeds_of("wall", n_tune, n_held):
        J.append(dict(id="wall", kind="traced", group="wall", set=st, seed=s, terrain="wall",
                      tp=dict(dist=0.15, angle=(20, 30, -25)[s % 3]), T=20.0))
    for name, ang, turn, at in CLIFF_APPROACHES:
        add("cliff", id="cliff", kind="traced", terrain="step_down", watch="cliff", x=name,
            tp=dict(h=CLIFF_H, at=at, angle=ang), cmd=(100, turn, 0), T=30.0)
    add("rough", id="rough", kind="traced", terrain="rough", tp=dict(h=0.03), T=30.0)
    for a in SLOPES:
        add("slopes", id="slope", kind="traced", terrain="slope", tp=dict(a=float(a)), x=a, T=20.0)
    for name, kw in FAULTS:
        add("faults", id="fault", kind="traced", terrain="flat", faults=kw, x=name, T=20.0)
    for name, _kind, kw in FAULT_LEGS:
        add("fault_legs", id="fault", kind="traced", terrain="flat", faults=kw, x=name, T=20.0)
    return J


JOB_IDS = ("single_leg_obstacle", "hole", "mg_tripod", "mg_slow", "mg_backward", "turn_in_place", "flat",
           "gait_ripple", "gait_slow", "backward", "field_1_5", "field_5", "step_up", "step_down", "wall", "cliff",
           "rough", "slope", "fault")


def _mean(v):
    return float(np.mean(v)) if len(v) else float("nan")


def summarise(res: list) -> list:
    sets = {"tune": {}, "held": {}}
    for r in res:
        if r is not None:
            sets[r["set"]].setdefault(r["id"], []).append(r)
    rows = []

    def row(exp, metric, paper, f, definition, note=""):
        """f(by id: list of results of one set) -> per-seed (or per-run) values."""
        vals = {}
        for st, by in sets.items():
            try:
                vals[st] = [float(x) for x in f(by)]
            except KeyError:               # a job left out (--only)
                vals[st] = []
        if not vals["tune"] and not vals["held"]:
            return

        def stat(v, k):
            if not v:
                return None
            return round(float(np.mean(v) if k == "m" else np.std(v)), 3)
        seeds_h = sorted({r["seed"] for rs in sets["held"].values() for r in rs})
        rows.append(dict(experiment=exp, metric=metric, paper=paper, value=stat(vals["tune"], "m"),
                         sd=stat(vals["tune"], "s"), n=len(vals["tune"]), value_heldout=stat(vals["held"], "m"),
                         sd_heldout=stat(vals["held"], "s"), n_heldout=len(vals["held"]),
                         seeds_heldout=[s for s in seeds_h], definition=definition, note=note))

    def per_seed(rs, f):
        out = {}
        for r in rs:
            out.setdefault(r["seed"], []).append(r)
        return [f(v) for _s, v in sorted(out.items())]

    def max_ok(rs, legs):
        # per leg the highest (deepest) value that succeeded, then the mean over the legs
        best = []
        for leg in legs:
            ok = [r["x"][1] for r in rs if r["x"][0] == leg and r["ok"] and not r["fallen"]]
            best.append(max(ok) * 100 if ok else 0.0)
        return float(np.mean(best))

    row("single_leg_obstacle", "cm", 8, lambda by: per_seed(by["single_leg_obstacle"], lambda v: max_ok(v, range(6))),
        f"Standing, one leg set down on a block: per leg the highest block (2..12 cm) it stays on with all six "
        f"feet on their surface (within 4 mm) and loaded (at least {LOAD_N:g} N each, that foot's on the block) on "
        f"90% of the last 2 s, no fall; mean over the six legs.")

    def max_placed_near(rs):
        best = []
        for leg in range(6):
            ok = [r["x"][1] for r in rs if r["x"][0] == leg and r["position_fraction"] >= HOLD_FRACTION
                  and not r["fallen"]]
            best.append(max(ok) * 100 if ok else 0.0)
        return float(np.mean(best))
    row("single_leg_obstacle_position_only", "cm", None,
        lambda by: per_seed(by["single_leg_obstacle"], max_placed_near),
        "As single_leg_obstacle by position alone (all six feet within 4 mm of their surface, loaded or not): the "
        "lenient reading the row once used, kept as a diagnosis.")
    row("hole_front_rear", "cm", 8, lambda by: per_seed(by["hole"], lambda v: max_ok(v, (0, 2, 3, 5))),
        f"Standing with one foot over a 12 cm square hole 2..14 cm deep: per leg the deepest whose floor carries "
        f"the foot (at least {LOAD_N:g} N on the floor, not the wall) with the other five feet on the ground and "
        f"loaded (at least {LOAD_N:g} N each), on 90% of the last 2 s; mean over legs 0 2 3 5.")
    row("hole_middle", "cm", 3, lambda by: per_seed(by["hole"], lambda v: max_ok(v, (1, 4))),
        "The same for the middle legs 1 and 4.")

    def max_reached(rs, legs):
        best = []
        for leg in legs:
            ok = [r["x"][1] for r in rs if r["x"][0] == leg and r["floor_fraction"] >= HOLD_FRACTION and not r["fallen"]]
            best.append(max(ok) * 100 if ok else 0.0)
        return float(np.mean(best))
    row("hole_front_rear_floor_only", "cm", None, lambda by: per_seed(by["hole"], lambda v: max_reached(v, (0, 2, 3, 5))),
        f"As hole_front_rear without the other five feet's contact: the deepest hole whose floor carries the foot "
        f"(at least {LOAD_N:g} N) on 90% of the last 2 s, no fall (not a success by itself: a diagnosis).")
    row("hole_middle_floor_only", "cm", None, lambda by: per_seed(by["hole"], lambda v: max_reached(v, (1, 4))),
        "The same for the middle legs 1 and 4.")

    def speed(i, sign=1.0):
        return lambda by: [sign * r["forward_speed_cm_s"] for r in by[i]]

    def heading(i):
        return lambda by: [abs(r["heading_deg"]) for r in by[i]]

    row("mg_tripod_speed", "cm/s", 6.6, speed("mg_tripod"),
        "Movement generation alone (mg_only=1), tripod: forward displacement over 10 s / 10 s.")
    row("mg_tripod_heading_change", "deg", None, heading("mg_tripod"),
        "Movement generation alone, tripod: |body yaw at the end - at the start| over 10 s.")
    row("mg_slow_speed", "cm/s", 2.2, speed("mg_slow"),
        "Movement generation alone, slow gait (cmd_gait 2): forward speed over 15 s.")
    row("mg_backward_speed", "cm/s", 6.6, speed("mg_backward", -1.0),
        "Movement generation alone, tripod, cmd_speed -100: backward speed over 10 s.")
    row("turn_in_place_360", "s", 20,
        lambda by: [360.0 / max(abs(r["turn_rate_deg_s"]), 1e-3) for r in by["turn_in_place"]],
        "The integrated controller, cmd_turn 100: 360 degrees / mean turn rate over 10 s.")
    row("flat_speed", "cm/s", 3, speed("flat"),
        "The integrated controller, tripod (cmd_gait 0), flat ground: forward speed over 20 s.")
    row("flat_stepping_legs", "legs", 2.2, lambda by: [r["mean_legs_stepping"] for r in by["flat"]],
        "Flat, 20 s: legs whose stepping light is on (walk.bl's Step: from its start until the controller "
        "sees the foot land), summed each tick, averaged over the run.")
    row("flat_stepping_legs_geometric", "legs", 2.2, lambda by: [r["mean_legs_in_swing"] for r in by["flat"]],
        "Flat, 20 s: feet more than 2 mm (metrics.SWING_GAP) above the terrain under them, summed each tick, "
        "averaged (ground truth).")
    row("flat_heading_change", "deg", None, heading("flat"),
        "Flat, 20 s: |heading change|, initial to final body yaw.")
    row("flat_drift", "cm", None, lambda by: [abs(r["distance_lateral_cm"]) for r in by["flat"]],
        "Flat, 20 s: |sideways displacement| across the initial heading.")
    row("gait_ripple_speed", "cm/s", None, speed("gait_ripple"),
        "The integrated controller, ripple gait (cmd_gait 1, rear step delay 1), flat: forward speed over 20 s.")
    row("gait_slow_speed", "cm/s", None, speed("gait_slow"),
        "The integrated controller, slow gait (cmd_gait 2), flat: forward speed over 20 s "
        "(the paper gives the slow gait only for movement generation: a third of the tripod's).")
    row("gait_slow_stepping_legs", "legs", None, lambda by: [r["mean_legs_stepping"] for r in by["gait_slow"]],
        "The integrated controller, slow gait: mean legs whose stepping light is on.")
    row("backward_speed", "cm/s", None, speed("backward", -1.0),
        "The integrated controller, tripod, cmd_speed -100, flat: backward speed over 20 s "
        "(the paper: movement generation's speeds are the same backwards).")

    def ratio(i):
        def f(by):
            flat = {r["seed"]: r["forward_speed_cm_s"] for r in by["flat"]}
            return [r["forward_speed_cm_s"] / flat[r["seed"]] for r in by[i] if flat.get(r["seed"], 0) > 0]
        return f

    fdef = (f"blocks {{h}} high, every one, 4..12 cm sides, covering {FIELD_FILL:.0%} of a "
            f"{FIELD_EXTENT + 0.5:g} x {2 * FIELD_WIDTH:g} m field "
            "from beside the start (random, overlapping)")
    for name, i, h, pspeed, plegs in (("1_5cm", "field_1_5", "1.5 cm", 2.5, None), ("5cm", "field_5", "5 cm", 1.75, 1.8)):
        d = fdef.format(h=h)
        row(f"obstacles_{name}_speed", "cm/s", pspeed, speed(i), f"Tripod through {d}: forward speed over 30 s.")
        row(f"obstacles_{name}_speed_ratio", "ratio", round(pspeed / 3.0, 3), ratio(i),
            "The same speed / the flat speed of the same seed (the paper's: its figure / 3 cm/s).")
        # (the paper gives the legs stepping for the 5 cm field only; the 1.5 cm field's shows the trend from flat)
        row(f"obstacles_{name}_stepping_legs", "legs", plegs, lambda by, i=i: [r["mean_legs_stepping"] for r in by[i]],
            f"Through {d}: mean legs whose stepping light is on.")
        row(f"obstacles_{name}_stepping_legs_geometric", "legs", plegs,
            lambda by, i=i: [r["mean_legs_in_swing"] for r in by[i]],
            f"Through {d}: mean feet more than 2 mm above the terrain under them.")
        row(f"obstacles_{name}_steps_meeting_block", "fraction", None,
            lambda by, i=i: [r["steps_meeting"] / max(1, r["steps"]) for r in by[i]],
            "Steps (stepping light runs) in which the leg touched a block, or within 0.1 s of landing.")

    row("step_up_max", "cm", 8, lambda by: per_seed(by["step_up"], step_max),
        "Tripod at a step 30 cm ahead, 4..14 cm high: the highest with the body centre 20 cm past the edge "
        "within 20 s, no fall, every lower step crossed too (0 when 4 cm fails).")
    row("cliff_down_max", "cm", 8, lambda by: per_seed(by["step_down"], step_max),
        "The same down a step 4..14 cm deep.")
    row("step_up_10cm", "fraction", None, lambda by: per_seed(by["step_up"], lambda v: float(step_max(v) >= 10)),
        "Seeds whose step_up_max is 10 cm or more (issue 12: steps up of 10 cm in at least 90% of seeds).")
    row("cliff_down_10cm", "fraction", None, lambda by: per_seed(by["step_down"], lambda v: float(step_max(v) >= 10)),
        "Seeds whose cliff_down_max is 10 cm or more (issue 12: 10 cm down in at least 90% of seeds).")
    row("wall_avoidance", "fraction", None,
        lambda by: [float(abs(r["heading_deg"]) > 30 and r["falls"] == 0) for r in by["wall"]],
        "A wall 15 cm ahead at 20, 30 or -25 degrees (by seed): turned away more than 30 degrees within 20 s, without falling.")

    def cliff_ok(r, strict=False):
        ok = r["falls"] == 0 and r["met"] and r["away"] and not r["touched_below"] \
            and r["body_over_cm"] <= 0 and r["hips_over_cm"] <= 0
        if strict:
            ok = ok and r["legs_over_cm"] <= 0 and r["whiskers_over_cm"] <= 0
        return ok
    cdef = ("A 20 cm cliff 30 cm ahead, met square, at 20 and 40 degrees, and 20 cm ahead on a curve (cmd_turn 25, "
            "a circle that stops short of 30 cm): within 30 s "
            "the robot backs 5 cm from its closest approach or turns 75 degrees from the edge's normal, with the "
            "body and hips never past the edge, nothing touching below its top, no fall")
    row("cliff_avoidance", "fraction", None, lambda by: [float(cliff_ok(r)) for r in by["cliff"]], cdef + ".")
    for name, _a, _t, _at in CLIFF_APPROACHES:
        row(f"cliff_avoidance_{name}", "fraction", None,
            lambda by, name=name: [float(cliff_ok(r)) for r in by["cliff"] if r["x"] == name],
            f"cliff_avoidance, approach {name}.")
    row("cliff_avoidance_strict", "fraction", None, lambda by: [float(cliff_ok(r, True)) for r in by["cliff"]],
        "cliff_avoidance with no part at all (feet and whiskers too) ever past the edge line.")
    row("cliff_leg_overhang", "cm", None, lambda by: [r["legs_over_cm"] for r in by["cliff"]],
        "At the cliff: how far any leg (foot, shank) reached past the edge line, the deepest of the run.")
    row("cliff_body_overhang", "cm", None, lambda by: [r["body_over_cm"] for r in by["cliff"]],
        "At the cliff: how far the body reached past the edge line, the deepest of the run (a pass needs 0 or less).")

    def stuck(i):
        return lambda by: [float(r["distance_forward_cm"] < STUCK_CM) for r in by[i]]

    def fell(i):
        return lambda by: [float(r["falls"] > 0) for r in by[i]]
    # issue 12: cliffs that are safe. Falls are the worst of the cliff's failures, and the global falls row mixes
    # them with the slopes' and counts events, not runs: a run of the cliff set that ever fell, its own row
    row("cliff_falls", "fraction", 0, fell("cliff"),
        "Cliff runs (every approach of cliff_avoidance) with a fall (tilt past 45 degrees).")
    row("rough_distance", "cm", None, lambda by: [r["distance_forward_cm"] for r in by["rough"]],
        "Tripod over seeded rough ground (a smooth heightfield, bumps up to 3 cm): forward distance in 30 s.")
    row("rough_falls", "fraction", 0, fell("rough"), "Rough ground runs with a fall (tilt past 45 degrees).")
    row("rough_stuck", "fraction", 0, stuck("rough"), f"Rough ground runs that walked less than {STUCK_CM:g} cm.")
    # (both fields: a run that falls or sticks counts in the speed rows too, but a fast seed can hide it there)
    for name, i, h in (("1_5cm", "field_1_5", "1.5 cm"), ("5cm", "field_5", "5 cm")):
        row(f"obstacles_{name}_falls", "fraction", 0, fell(i), f"{h} field runs with a fall.")
        row(f"obstacles_{name}_stuck", "fraction", 0, stuck(i), f"{h} field runs that walked less than {STUCK_CM:g} cm.")
    for a in SLOPES:
        row(f"slope_{a:+d}_distance", "cm", None,
            lambda by, a=a: [r["distance_forward_cm"] for r in by["slope"] if r["x"] == a],
            f"Tripod on a plane inclined {a:+d} degrees (up ahead when positive): horizontal distance in 20 s.")
    row("slope_falls", "fraction", 0, fell("slope"), "Slope runs (-30..+30 degrees) with a fall.")
    for name, kw in FAULTS:
        what = ", ".join(f"{k}={v}" for k, v in kw.items())
        row(f"fault_{name}_distance", "cm", None,
            lambda by, name=name: [r["distance_forward_cm"] for r in by["fault"] if r["x"] == name],
            f"Tripod on flat ground with the fault {what} (faults.py): forward distance in 20 s "
            f"(beside flat_speed x 20 s without it).")
        row(f"fault_{name}_speed_ratio", "ratio", None,
            lambda by, name=name: ratio("fault")({"flat": by["flat"], "fault": [r for r in by["fault"] if r["x"] == name]}),
            f"The speed with {what} / the flat speed of the same seed (issue 12's goal: at least 0.5 for one "
            f"force sensor stuck or dead or one leg frozen, with 0 falls; about 1 for a payload).",
            note=FAULT_NOTES.get(name, ""))
        row(f"fault_{name}_falls", "fraction", 0,
            lambda by, name=name: [float(r["falls"] > 0) for r in by["fault"] if r["x"] == name],
            f"The runs with {what} that fell.")
    # the goal per leg (its ratio over its seeds), then per kind the worst leg's and the falls of all six
    for name, _kind, kw in FAULT_LEGS:
        what = ", ".join(f"{k}={v}" for k, v in kw.items())
        row(f"fault_{name}_speed_ratio", "ratio", None,
            lambda by, name=name: ratio("fault")({"flat": by["flat"], "fault": [r for r in by["fault"] if r["x"] == name]}),
            f"Tripod on flat ground, 20 s, with {what} (faults.py): the speed / the flat speed of the same seed "
            f"(issue 12's goal: at least 0.5, with 0 falls).")
    for kind, _make in FAULT_KINDS:
        names = [n for n, k, _kw in FAULT_LEGS if k == kind]

        def worst(by, names=names):
            per_leg = [ratio("fault")({"flat": by["flat"], "fault": [r for r in by["fault"] if r["x"] == n]}) for n in names]
            means = [float(np.mean(v)) for v in per_leg if v]
            return [min(means)] if len(means) == len(names) else []
        row(f"fault_{kind}_worst_speed_ratio", "ratio", 0.5, worst,
            f"`{kind}` on each leg in turn: the lowest of the six legs' mean speed ratios (issue 12's goal: "
            f"at least 0.5 for every leg). n is 1: one figure over all the group's seeds.")
        row(f"fault_{kind}_falls", "fraction", 0,
            lambda by, names=names: [float(r["falls"] > 0) for r in by["fault"] if r["x"] in names],
            f"The runs with `{kind}` on any one leg that fell.")
    falls = lambda rs: sum(int(r.get("falls", 0)) + int(r.get("fallen", False)) for r in rs)
    t_runs = [r for rs in sets["tune"].values() for r in rs]
    h_runs = [r for rs in sets["held"].values() for r in rs]
    rows.append(dict(experiment="falls", metric="count", paper=0, value=falls(t_runs), sd=0.0, n=len(t_runs),
                     value_heldout=falls(h_runs), sd_heldout=0.0, n_heldout=len(h_runs),
                     seeds_heldout=sorted({r["seed"] for r in h_runs}),
                     definition="Falls (tilt past 45 degrees) summed over every run of the set.", note=""))
    return rows


def table(rows: list) -> str:
    def f(v, w, p=2):
        return f"{'-':>{w}}" if v is None else f"{v:>{w}.{p}f}"
    lines = [f"{'experiment':<40} {'metric':<8} {'paper':>6} {'ours':>8} {'sd':>6} {'n':>4} "
             f"{'held-out':>8} {'sd':>6} {'n':>4}"]
    for r in rows:
        p = "-" if r["paper"] is None else f"{r['paper']:g}"
        lines.append(f"{r['experiment']:<40} {r['metric']:<8} {p:>6} {f(r['value'], 8)} {f(r['sd'], 6)} {r['n']:>4} "
                     f"{f(r['value_heldout'], 8)} {f(r['sd_heldout'], 6)} {r['n_heldout']:>4}")
    return "\n".join(lines)


def main(argv=None) -> int:
    global PROGRAM, LINK
    ap = argparse.ArgumentParser(prog="python -m sim_harness.eval", description=__doc__)
    ap.add_argument("--out", default="out/eval.json")
    ap.add_argument("--program", default=PROGRAM, help="the controller (default %(default)s)")
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--seeds", type=int, default=None,
                    help="tuning seeds 0..N-1 for every row (default: each row's own count, README)")
    ap.add_argument("--heldout", type=int, default=None,
                    help=f"held-out seeds {HELDOUT_BASE}..{HELDOUT_BASE}+N-1 for every row (default: each row's own)")
    ap.add_argument("--engine", default="local", choices=("local", "pool"),
                    help="local: Ray on this machine (the fork pool where Ray is not installed); pool: the fork pool")
    ap.add_argument("--params", default=None, metavar="FILE",
                    help="a parameter file (TOML, name = value: python -m sim_harness.tune writes one) for every run")
    ap.add_argument("--address", default=None, metavar="ADDR", help="run on this Ray cluster (ray start --head)")
    ap.add_argument("--only", action="append", default=[], metavar="JOB",
                    help="run only this job id (repeatable): " + ", ".join(JOB_IDS))
    ap.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                    help="set a parameter of the program in every run (repeatable), for experiments")
    ap.add_argument("--link", default=LINK, choices=("none", "paper"),
                    help="the serial line between robot and controller (default %(default)s: section 2.2's)")
    ap.add_argument("--no-plot", action="store_true", help="write no eval.png")
    a = ap.parse_args(argv)
    bad = [j for j in a.only if j not in JOB_IDS]
    if bad:
        ap.error(f"unknown job {', '.join(bad)}; choose from {', '.join(JOB_IDS)}")
    for k, v in (("--seeds", a.seeds), ("--heldout", a.heldout)):
        if v is not None and v < 0:
            ap.error(f"{k} must be 0 or more")
    extra = {}
    for kv in a.param:
        k, _, v = kv.partition("=")
        try:
            extra[k.strip()] = int(v)
        except ValueError:
            ap.error(f"--param {kv}: expected NAME=INTEGER")
    os.makedirs(os.path.dirname(a.out) or ".", exist_ok=True)
    PROGRAM, LINK = a.program, a.link
    _controller()                       # compile once, before the workers fork
    if a.params:
        from .params import ParamsError, load
        try:
            _CTRL.set_params(load(a.params, _CTRL.manifest))
        except ParamsError as e:
            print(f"error: {e}", file=sys.stderr)
            return 2
    gait_png = os.path.join(os.path.dirname(a.out), "eval_gait_flat.png")    # beside the table
    J = [j for j in jobs(a.seeds, a.heldout, gait_png) if not a.only or j["id"] in a.only]
    for j in J:
        j["params"] = {**extra, **j.get("params", {})}
        j.setdefault("link", LINK)
    sim_s = sum(j["T"] for j in J)
    print(f"eval: {len(J)} runs of {PROGRAM} ({sim_s:.0f} simulated s), noise {NOISE:g}, link {LINK}, "
          f"{a.workers} workers", file=sys.stderr)
    from .engine import EngineError, run_jobs
    try:
        res = run_jobs(run_job, J, workers=a.workers, engine=a.engine, address=a.address, label="eval")
    except EngineError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    rows = summarise(res)
    with open(a.out, "w") as f:
        json.dump(rows, f, indent=1)
    runs = os.path.splitext(a.out)[0] + "_runs.json"
    with open(runs, "w") as f:           # every run's own figures, to see which seed did what
        json.dump([{k: v for k, v in r.items() if not isinstance(v, np.ndarray)} for r in res], f, indent=0,
                  default=str)
    print(table(rows))
    wrote = [a.out, runs]
    if not a.no_plot:
        from . import plots
        png = os.path.splitext(a.out)[0] + ".png"
        plots.eval_figure(rows, png)
        wrote.append(png)
    if any(j.get("gait_png") for j in J):
        wrote.append(gait_png)
    print("wrote " + ", ".join(wrote))
    return 0


if __name__ == "__main__":
    sys.exit(main())
