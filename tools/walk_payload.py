"""walk.bl carrying a payload on flat ground (issue 12, "payload-independent contact"): what the beta
servos and the contact sensor do with it. Per run: forward speed (cm/s, from 2 s on), steps begun, mean
legs stepping, the fraction of stance ticks (a foot in contact) with its beta servo at its stall torque,
the body's mean height (cm), LoadScale's mean scale, and the ticks from a stepped foot's touchdown to
GroundContact's ground (median, mean). Tuning seeds only (the eval's held-out seeds are >= 1000).

    python tools/walk_payload.py --payload 0,0.5,1 --seeds 0,1,2,3
    python tools/walk_payload.py --payload 1 --seeds 0,1 --param load_max=256          # no threshold scaling
    python tools/walk_payload.py --payload 0,1 --seeds 0,1 --spec servo_torque=0.8      # a diagnostic robot
"""
from __future__ import annotations

import argparse
import os
import sys

import mujoco
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from sim_harness.controller import load_program  # noqa: E402
from sim_harness.faults import Faults  # noqa: E402
from sim_harness.loop import FOOT_FORCE, Episode, Scenario  # noqa: E402
from sim_harness.model import RobotSpec  # noqa: E402


def run(prog, payload: float, seed: int, seconds: float, params: dict, spec: RobotSpec | None, gait: int) -> dict:
    c = prog.clone()
    ep = Episode(c, Scenario("flat", seed=seed, noise=1.0, faults=Faults.parse(f"payload={payload:g}" if payload else ""),
                             link="paper", commands=(100, 0, gait)), spec=spec)
    for k, v in params.items():       # after Episode: P_init resets parameters
        c.params()[k] = v
    m, d = ep.m, ep.d
    stall = m.actuator_forcerange[ep.ib, 1]
    n = int(round(seconds * 100))
    st, og, touch, sat = (np.zeros((n, 6), bool) for _ in range(4))
    z, x, scale = np.zeros(n), np.zeros(n), np.zeros(n)
    for k in range(n):
        ep.tick()
        st[k], og[k] = c.actuator("stepping"), c.actuator("on_ground")
        touch[k] = d.sensordata[ep.sensors.adr_feet] > FOOT_FORCE
        sat[k] = np.abs(d.actuator_force[ep.ib]) >= 0.98 * stall
        z[k], x[k], scale[k] = d.xpos[1, 2], d.xpos[1, 0], c.actuator("load_scale")
    k0 = 200
    lat = []
    for leg in range(6):
        k = 1
        while k < n:
            if st[k, leg] and not st[k - 1, leg]:
                j = k
                while j < n and touch[j, leg]:
                    j += 1                      # lift-off
                while j < n and not touch[j, leg]:
                    j += 1                      # touchdown
                t0 = j
                while j < n and not og[j, leg]:
                    j += 1                      # heard
                if j < n:
                    lat.append(j - t0)
                k = j
            k += 1
    return dict(speed=100 * (x[-1] - x[k0]) / ((n - k0) / 100), steps=int(((st[1:]) & ~st[:-1]).sum()),
                stepping=float(st.mean() * 6), stall=float(sat[touch].mean()), height=100 * float(z[k0:].mean()),
                scale=float(scale[k0:].mean()), heard=(float(np.median(lat)), float(np.mean(lat))) if lat else None)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--payload", default="0,1", help="kg, comma-separated")
    ap.add_argument("--seeds", default="0,1")
    ap.add_argument("--seconds", type=float, default=20.0)
    ap.add_argument("--gait", type=int, default=0, help="cmd_gait")
    ap.add_argument("--param", action="append", default=[], metavar="NAME=VALUE")
    ap.add_argument("--spec", action="append", default=[], metavar="FIELD=VALUE", help="a RobotSpec field (diagnostics)")
    a = ap.parse_args(argv)
    seeds = [int(s) for s in a.seeds.split(",")]
    if any(s >= 1000 for s in seeds):
        raise SystemExit("tools/walk_payload.py: seeds >= 1000 are the eval's held-out seeds")
    params = {k: int(v) for k, v in (p.split("=", 1) for p in a.param)}
    spec = RobotSpec(**{k: float(v) for k, v in (p.split("=", 1) for p in a.spec)}) if a.spec else None
    prog = load_program("controllers/walk.bl")
    print("payload seed  speed steps stepping stall height scale heard(median,mean)")
    for p in [float(v) for v in a.payload.split(",")]:
        rs = []
        for s in seeds:
            r = run(prog, p, s, a.seconds, params, spec, a.gait)
            rs.append(r)
            print(f"{p:7g} {s:4d} {r['speed']:6.2f} {r['steps']:5d} {r['stepping']:8.2f} {r['stall']:5.2f} "
                  f"{r['height']:6.2f} {r['scale']:5.0f} {r['heard']}", flush=True)
        print(f"{p:7g} mean {np.mean([r['speed'] for r in rs]):6.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
