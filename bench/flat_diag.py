"""Where the integrated walk.bl's time goes on flat ground, per leg: its own lights over a run.

    .venv/bin/python bench/flat_diag.py [--link paper] [--seeds 0,1,2] [--duration 20]
        [--cmd 100,0,0] [--param NAME=VALUE ...]

Per run: forward speed, legs stepping (the `stepping` lights), and per leg: steps, the mean step
time (light on), how much of it the foot was already on the ground (ground truth) before the light
went out (the landing heard late), Land's time in stance (a stance leg's force dip), the time
`on_ground` was off in stance, and faults.bl's force_broken / leg_lost lights.
"""
from __future__ import annotations

import argparse
import os
import sys

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from sim_harness.controller import load_program  # noqa: E402
from sim_harness.loop import Episode, Scenario  # noqa: E402
from sim_harness import metrics  # noqa: E402
from sim_harness.faults import Faults  # noqa: E402

LIGHTS = ("stepping", "land_active", "search_active", "on_ground", "force_broken", "leg_lost", "skip_fired")


def run(base, seed, a, params):
    c = base.clone()
    cmd = tuple(int(v) for v in a.cmd.split(","))
    ep = Episode(c, Scenario(a.terrain, seed=seed, noise=a.noise, link=a.link, commands=cmd,
                            faults=Faults.parse(a.faults) if a.faults else Faults()))
    for k, v in params.items():
        c.params()[k] = v
    n = int(round(a.duration * 100))
    rec = {k: np.zeros((n, 6), bool) for k in LIGHTS}
    feet = np.zeros((n, 6), bool)
    pos = np.zeros((n, 3))
    quat = np.zeros((n, 4))
    for t in range(n):
        ep.tick()
        for k in LIGHTS:
            rec[k][t] = np.array(c.actuators[k][0], dtype=bool)
        tr = ep.sensors.truth(ep.d)
        feet[t] = tr["feet"]
        pos[t] = tr["pos"]
        quat[t] = tr["quat"]
    return rec, feet, pos, quat


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--link", default="paper", choices=("none", "paper"))
    p.add_argument("--terrain", default="flat")
    p.add_argument("--duration", type=float, default=20.0)
    p.add_argument("--noise", type=float, default=1.0)
    p.add_argument("--seeds", default="0,1,2")
    p.add_argument("--cmd", default="100,0,0")
    p.add_argument("--param", action="append", default=[])
    p.add_argument("--faults", default="", help="faults.py's words, e.g. frozen-servo=LM:beta")
    p.add_argument("--program", default=os.path.join(ROOT, "controllers", "walk.bl"))
    p.add_argument("--quiet", action="store_true")
    a = p.parse_args()
    params = {k: int(v) for k, v in (s.split("=") for s in a.param)}
    base = load_program(a.program)
    sp, stp, turns = [], [], []
    for seed in (int(s) for s in a.seeds.split(",")):
        rec, feet, pos, quat = run(base, seed, a, params)
        T = len(pos) / 100
        v = (pos[-1, 0] - pos[0, 0]) * 100 / T
        yaw = np.degrees(np.unwrap(metrics.yaw_of(quat)))
        sp.append(v)
        stp.append(rec["stepping"].sum(1).mean())
        turns.append(yaw[-1] - yaw[0])
        print(f"seed {seed}: {v:.2f} cm/s, stepping {stp[-1]:.2f}, yaw {yaw[-1] - yaw[0]:+.1f} deg", flush=True)
        if a.quiet:
            continue
        for leg in range(6):
            s = rec["stepping"][:, leg]
            starts = np.nonzero(s[1:] & ~s[:-1])[0] + 1
            ends = np.nonzero(~s[1:] & s[:-1])[0] + 1
            durs, late = [], []
            for e in ends:
                b = starts[starts < e]
                if not len(b):
                    continue
                durs.append(e - b[-1])
                k = e
                while k > b[-1] and feet[k - 1, leg]:
                    k -= 1
                late.append(e - k)
            stance = ~s
            land_st = (rec["land_active"][:, leg] & stance).sum()
            off_st = (~rec["on_ground"][:, leg] & stance).sum()
            print(f"  leg {leg}: {len(starts):2d} steps, step {np.mean(durs) if durs else 0:5.1f} ticks"
                  f" (heard late {np.mean(late) if late else 0:4.1f}), stance {stance.sum() / max(len(starts), 1):5.1f}"
                  f" ticks a step, Land in stance {land_st:4d}, unloaded in stance {off_st:4d},"
                  f" search {rec['search_active'][:, leg].sum():3d}, skip {rec['skip_fired'][:, leg].sum():3d},"
                  f" broken {'first %d' % np.argmax(rec['force_broken'][:, leg]) if rec['force_broken'][:, leg].any() else '-'},"
                  f" lost {'first %d' % np.argmax(rec['leg_lost'][:, leg]) if rec['leg_lost'][:, leg].any() else '-'}")
    print(f"mean {np.mean(sp):.2f} cm/s (sd {np.std(sp, ddof=1) if len(sp) > 1 else 0:.2f}), stepping {np.mean(stp):.2f},"
          f" yaw {np.mean(turns):+.1f} deg")
    return 0


if __name__ == "__main__":
    sys.exit(main())
