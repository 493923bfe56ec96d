"""Benchmark: simulated seconds per wall second with the controller in the loop, against MuJoCo
stepping the same model alone, and the cost of one controller tick through ctypes.

The loop is Episode.run: the sensor model (noise `--noise`, default 1: the eval's), the link
(`--link`), the controller, the servos, the trace. MuJoCo alone is mj_step on the same model with
the same servo model (servo.c, MuJoCo's mjcb_control, is part of the model and runs inside mj_step
in both), replaying the servo commands the loop gave, so both make the same motion. The loop ticks
in C (sensors.c: the sensors, the controller's tick, the servo commands and the trace's rows, one
call before mj_step and one after); beside it the Python tick (Episode.tick with read_vec_py, the
reference, as before sensors.c). The three run interleaved, best of `--repeat` each, in one
process: the machine's load slows all alike."""
from __future__ import annotations

import json
import time

import mujoco
import numpy as np

from .loop import Episode, Scenario

_ROWS = {k: np.zeros((1, 1)) for k in ("reading", "alpha", "beta", "cmd", "sd", "fx")}


def bench(ctrl, args) -> int:
    """Time `ctrl` (made by the command line from args.program) on args.terrain; print the figures."""
    from .engine import Steps
    sc = Scenario(args.terrain, noise=args.noise, link=args.link)
    D = args.duration
    steps = Steps(2 + args.repeat, "bench")

    # MuJoCo alone replays the controls the controller gave, so both make the same motion
    steps.start(f"one run of {D:g} simulated s for the servo commands MuJoCo alone replays")
    replay = Episode(ctrl, sc).run(D).ctrl

    def mujoco_alone():
        ep = Episode(ctrl, sc)
        m, d, n = ep.m, ep.d, ep.nstep
        ctrl_v = ep.v_cmd
        t0 = time.perf_counter()
        for row in replay:
            ctrl_v[:] = row
            mujoco.mj_step(m, d, nstep=n)
        return time.perf_counter() - t0

    def in_loop(python_tick=False):
        ep = Episode(ctrl, sc)
        if python_tick:
            ep.sensors.read_vec = ep.sensors.read_vec_py      # and so run() takes Episode.tick
        t0 = time.perf_counter()
        ep.run(D)
        return time.perf_counter() - t0

    # interleaved, best of five each: other work on the machine slows them alike
    alone, loop, loop_py = float("inf"), float("inf"), float("inf")
    for k in range(args.repeat):
        steps.start(f"round {k + 1} of {args.repeat}: MuJoCo alone, the loop with the C tick, "
                    "with the Python tick")
        alone, loop = min(alone, mujoco_alone()), min(loop, in_loop())
        loop_py = min(loop_py, in_loop(True))

    N = 20000
    steps.start(f"the controller's tick ({N} calls) and the sensor read ({N // 4})")
    ep = Episode(ctrl, sc)
    readings = ep.sensors.read_vec(ep.d)
    t0 = time.perf_counter()
    for _ in range(N):
        ctrl.tick_vec(*readings)
    tick_us = (time.perf_counter() - t0) / N * 1e6
    raw_us = None
    if hasattr(ctrl, "_tick"):
        f, a, b, c = ctrl._tick, ctrl._p_state, ctrl._p_sens, ctrl._p_act
        t0 = time.perf_counter()
        for _ in range(N):
            f(a, b, c)
        raw_us = (time.perf_counter() - t0) / N * 1e6
    t0 = time.perf_counter()
    for _ in range(N // 4):
        ep.sensors.read_vec(ep.d)
    read_us = (time.perf_counter() - t0) / (N // 4) * 1e6
    ep = Episode(ctrl, sc)
    t0 = time.perf_counter()
    for _ in range(N // 4):
        ep.sensors.read_vec_py(ep.d)
    read_py_us = (time.perf_counter() - t0) / (N // 4) * 1e6
    steps = int(round(D / ep.m.opt.timestep))
    res = {
        "program": args.program, "terrain": args.terrain, "noise": args.noise, "link": args.link,
        "sim_s": D, "tick_hz": ctrl.tick_hz, "physics_steps_per_tick": ep.nstep,
        "tick": "C (sensors.c)" if ep.c_tick(_ROWS, range(6)) is not None else
                ("Python (Episode.tick), sensors in C" if ep.sensors._c is not None else "Python, sensors in Python"),
        "mujoco_alone_sim_s_per_wall_s": round(D / alone, 1),
        "with_controller_sim_s_per_wall_s": round(D / loop, 1),
        "with_controller_python_tick_sim_s_per_wall_s": round(D / loop_py, 1),
        "mujoco_steps_per_s": round(steps / alone),
        "overhead_pct": round(100 * (loop - alone) / alone, 1),
        "overhead_python_tick_pct": round(100 * (loop_py - alone) / alone, 1),
        "loop_us_per_tick_over_mujoco": round((loop - alone) / (D * ctrl.tick_hz) * 1e6, 2),
        "tick_us": round(tick_us, 2), "tick_c_call_us": None if raw_us is None else round(raw_us, 2),
        "sensor_read_us": round(read_us, 2), "sensor_read_python_us": round(read_py_us, 2),
    }
    w = max(len(k) for k in res)
    for k, v in res.items():
        print(f"  {k:<{w}}  {v}")
    print(f"  (MuJoCo alone: mj_step with servo.c as mjcb_control, replaying the loop's servo commands)")
    print(f"  target: the loop adds under 10% to MuJoCo's time: "
          f"{'met' if res['overhead_pct'] < 10 else 'NOT met'}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(res, f, indent=1, sort_keys=True)
    return 0
