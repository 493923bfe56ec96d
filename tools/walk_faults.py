"""walk.bl with one fault at a time (issue 12, "faults survived"): speed against the flat speed of
the same seeds, falls, and runs that stood still, over tuning seeds (0..23 only: the eval's
held-out seeds are never used to choose anything).

    python tools/walk_faults.py --seeds 20 --faults dead,stuck,frozen --legs 0,1,2,3,4,5
    python tools/walk_faults.py --trace 1 --faults frozen --legs 1      # one run's timeline, seed 1

A fault is `dead` (force_beta reads 0), `stuck` (force_beta stuck at --stuck counts, a loaded
reading), `frozen` (both servos of the leg hold where they are), one per leg of --legs, or
`payload` (--payload kg on the body, no leg).
"""
from __future__ import annotations

import argparse
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from sim_harness import metrics  # noqa: E402
from sim_harness.engine import run_jobs  # noqa: E402
from sim_harness.faults import Faults  # noqa: E402
from sim_harness.loop import Episode, Scenario  # noqa: E402

PROGRAM = "controllers/walk.bl"
NAMES = ("LF", "LM", "LR", "RF", "RM", "RR")
_CTRL = None


def _ctrl():
    global _CTRL
    if _CTRL is None:
        from sim_harness.controller import load_program
        _CTRL = load_program(PROGRAM)
    return _CTRL.clone()


def one(job):
    c = _ctrl()
    sc = Scenario(job.get("terrain", "flat"), job.get("tp", {}), job["seed"], job["noise"],
                  commands=tuple(job["cmd"]), faults=Faults.parse(job["faults"]), link=job["link"])
    ep = Episode(c, sc)
    for k, v in job.get("params", {}).items():
        c.params()[k] = v
    tr = ep.run(job["T"])
    mt = metrics.compute(tr)
    x = tr.pos[:, 0]
    return dict(case=job["case"], seed=job["seed"], speed=mt["forward_speed_cm_s"], falls=mt["falls"],
                heading=mt["heading_deg"], stuck=mt["time_stuck_s"], max_x=float(x.max()),
                path=mt["path_length_cm"], lost=bits(np.array(c.actuator("leg_lost"), dtype=bool)),
                broken=bits(np.array(c.actuator("force_broken"), dtype=bool)))


def bits(v):
    return "".join("1" if x else "." for x in v)


def trace(fault, seed, a, params):
    """One run, printed every 0.2 s: where the body is, its heading, and what the controller sees and
    does (the faulted leg's force reading as the controller got it, the lights per leg LF..RR)."""
    c = _ctrl()
    sc = Scenario("flat", {}, seed, a.noise, commands=tuple(int(x) for x in a.cmd.split(",")),
                  faults=Faults.parse(fault), link=a.link)
    ep = Episode(c, sc)
    for k, v in params.items():
        c.params()[k] = v
    print(f"{fault}, seed {seed}, link {a.link}")
    print("    t      x  head  force_beta (LF..RR)          stepping ground broken lost   land   search body")
    lights = ("stepping", "on_ground", "force_broken", "leg_lost", "land_active", "search_active")
    for k in range(int(round(a.T * 100))):
        r, _a, _b = ep.tick()
        if k % 20 == 0:
            t = ep.sensors.truth(ep.d)
            yaw = float(np.degrees(metrics.yaw_of(np.array([t["quat"]]))[0]))
            f = np.array(c.sensors["force_beta"][0])
            fs = " ".join(f"{int(v):4d}" for v in f)
            ls = " ".join(bits(np.array(c.actuator(n), dtype=bool)) for n in lights)
            body = int(np.asarray(c.actuator("body_reflexes")).ravel()[0])
            print(f"{k / 100:5.1f} {t['pos'][0] * 100:6.1f} {yaw:5.1f}  {fs}  {ls} {body:3d}")


def fault_text(kind, leg, stuck):
    n = NAMES[leg]
    if kind == "dead":
        return f"dead-force={n}"
    if kind == "stuck":
        return f"stuck-force={n}={stuck}"
    if kind == "frozen":
        return f"frozen-servo={n}:both"
    if kind == "payload":
        return f"payload={stuck}"
    raise SystemExit(f"unknown fault {kind}")


def main(argv=None):
    global PROGRAM
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=6)
    ap.add_argument("--first-seed", type=int, default=0)
    ap.add_argument("--faults", default="dead,stuck,frozen")
    ap.add_argument("--legs", default="0,1,2,3,4,5")
    ap.add_argument("--stuck", type=int, default=300)
    ap.add_argument("--payload", type=float, default=1.0, help="kg, for the fault `payload`")
    ap.add_argument("--T", type=float, default=20.0)
    ap.add_argument("--noise", type=float, default=1.0)
    ap.add_argument("--link", default="paper")
    ap.add_argument("--cmd", default="100,0,0")
    ap.add_argument("--param", action="append", default=[])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--no-flat", action="store_true")
    ap.add_argument("--program", default=PROGRAM)
    ap.add_argument("--trace", type=int, default=None, metavar="SEED",
                    help="print one run's timeline (the first fault of --faults on the first of --legs)")
    a = ap.parse_args(argv)
    PROGRAM = a.program
    seeds = list(range(a.first_seed, a.first_seed + a.seeds))
    if max(seeds) > 23:
        raise SystemExit("tuning seeds are 0..23")
    params = {}
    for p in a.param:
        k, _e, v = p.partition("=")
        params[k] = int(v)
    if a.trace is not None:
        if a.trace > 23:
            raise SystemExit("tuning seeds are 0..23")
        kind = a.faults.split(",")[0]
        f = "none" if kind in ("", "none") else fault_text(kind, int(a.legs.split(",")[0]),
                                                           a.payload if kind == "payload" else a.stuck)
        return trace(f, a.trace, a, params)
    cmd = tuple(int(x) for x in a.cmd.split(","))
    cases = [] if a.no_flat else [("flat", "none")]
    for kind in [k for k in a.faults.split(",") if k]:
        if kind == "payload":
            cases.append((f"payload-{a.payload:g}kg", fault_text(kind, 0, a.payload)))
            continue
        for leg in [int(x) for x in a.legs.split(",") if x]:
            cases.append((f"{kind}-{NAMES[leg]}", fault_text(kind, leg, a.stuck)))
    jobs = [dict(case=name, faults=f, seed=s, noise=a.noise, link=a.link, cmd=cmd, T=a.T, params=params)
            for name, f in cases for s in seeds]
    res = run_jobs(one, jobs, workers=a.workers, label="runs")
    by = {}
    for r in res:
        by.setdefault(r["case"], []).append(r)
    flat = np.mean([r["speed"] for r in by.get("flat", [])]) if "flat" in by else None
    print(f"{'case':12s} {'speed':>7s} {'sd':>6s} {'min':>6s} {'ratio':>6s} {'falls':>5s} {'n':>3s}  worst seeds"
          "            legs out at the end (LF..RR: runs)")
    for name, rs in by.items():
        v = np.array([r["speed"] for r in rs])
        falls = sum(r["falls"] for r in rs)
        ratio = v.mean() / flat if flat else float("nan")
        worst = sorted(rs, key=lambda r: r["speed"])[:3]
        w = " ".join(f"{r['seed']}:{r['speed']:.2f}{'F' if r['falls'] else ''}" for r in worst)
        out = np.sum([[ch == "1" for ch in r["lost"]] for r in rs], axis=0)
        print(f"{name:12s} {v.mean():7.2f} {v.std():6.2f} {v.min():6.2f} {ratio:6.2f} {falls:5d} {len(rs):3d}  {w:22s} "
              + " ".join(str(int(k)) for k in out))


if __name__ == "__main__":
    main()
