"""walk.bl at the eval's cliff (issue 12, "cliffs that are safe"): for each cliff run of the eval (the
20 cm drop met square, at 20 and 40 degrees, and on the curve), when cliff avoidance first lit, how far
the body was past the edge then, its light's episodes, whether the lights that quiet it were on before
(`climbing`: steps anticipation's climbing mode, which makes `face`; `descending`: a middle leg standing
well below its rear leg), and when and how far over the robot first fell (tilt past 45 degrees). Over the
paper's serial link at noise 1, as the eval runs them; tuning seeds only (0..N-1).

    python tools/cliff_survey.py --seeds 4
    python tools/cliff_survey.py --seeds 4 --param cliff_patience=1 --workers 2

A line per run:
    approach seed | cue t (s), body over the edge then (cm) | fall t, over then | max over | light episodes
The light (body_reflexes bit 32) is on in Wary, Back and Turn alike; `-` where it never lit or the run
never fell.
"""
from __future__ import annotations

import argparse
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from sim_harness import eval as E  # noqa: E402
from sim_harness import metrics  # noqa: E402
from sim_harness.engine import run_jobs  # noqa: E402

LIGHTS = ("stepping", "body_reflexes", "climbing", "descending")


def one(job: dict) -> dict:
    E.LIGHTS = LIGHTS
    E.Probe.__init__.__defaults__ = (LIGHTS,)
    c, ep = E._episode(job)
    rec = []
    E._cliff_watch(c, ep, rec)
    tr = ep.run(job["T"])
    over = np.array(rec)[:, 0] * 100                       # the body's reach past the edge line, cm
    light = (c.light("body_reflexes").astype(int) & 32) != 0
    tilt = np.degrees(np.arccos(np.clip(metrics.up_z(tr.quat), -1, 1)))
    fall = int(np.argmax(tilt > metrics.FALL_TILT_DEG)) if (tilt > metrics.FALL_TILT_DEG).any() else -1
    cue = int(np.argmax(light)) if light.any() else -1
    until = fall if fall >= 0 else len(light)
    f = np.concatenate([[False], light, [False]]).astype(np.int8)
    d = np.diff(f)
    episodes = [(s / 100, e / 100) for s, e in zip(np.flatnonzero(d == 1), np.flatnonzero(d == -1))]
    return dict(x=job["x"], seed=job["seed"], cue=cue / 100 if cue >= 0 else None,
                over_cue=float(over[cue]) if cue >= 0 else None,
                fall=fall / 100 if fall >= 0 else None, over_fall=float(over[fall]) if fall >= 0 else None,
                max_over=float(over.max()), episodes=episodes,
                climbing=bool(c.light("climbing")[:until].any()),
                descending=bool(c.light("descending")[:until].any()))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, default=4, help="tuning seeds 0..N-1 (never the held-out ones)")
    ap.add_argument("--param", action="append", default=[], help="NAME=VALUE, a walk.bl parameter")
    ap.add_argument("--program", default=E.PROGRAM)
    ap.add_argument("--workers", type=int, default=1)
    a = ap.parse_args(argv)
    E.PROGRAM = a.program
    params = {}
    for kv in a.param:
        k, _, v = kv.partition("=")
        params[k] = int(v)
    jobs = [dict(j, params=dict(j.get("params", {}), **params)) for j in E.jobs(a.seeds, 0) if j["id"] == "cliff"]
    assert all(j["seed"] < E.HELDOUT_BASE for j in jobs)
    res = run_jobs(one, jobs, workers=a.workers, engine="pool", label="cliff runs")

    def t(v, fmt="5.2f"):
        return "    -" if v is None else format(v, fmt)
    for r in res:
        eps = " ".join(f"{s:.1f}-{e:.1f}" for s, e in r["episodes"][:8]) + (" ..." if len(r["episodes"]) > 8 else "")
        quiet = ("climbing " if r["climbing"] else "") + ("descending " if r["descending"] else "")
        print(f"{r['x']:>5} s{r['seed']} | cue {t(r['cue'])} over {t(r['over_cue'], '5.1f')} | fall {t(r['fall'])} "
              f"over {t(r['over_fall'], '5.1f')} | max over {r['max_over']:5.1f} | {quiet}light {eps or '-'}")
    n = sum(r["fall"] is not None for r in res)
    print(f"runs falling {n} of {len(res)}; never lit before the fall or the end "
          f"{sum(r['cue'] is None or (r['fall'] is not None and r['cue'] > r['fall']) for r in res)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
