"""Hardware in the loop: the on-board firmware in simavr is the simulated robot's microcontroller.

usage: python -m sim_harness.hil --program controllers/walk.bl [--mcu atmega2560] [--terrain rough]
                                 [--seed 0] [--noise 0] [--duration 20] [--faults F] [--out out/hil]
(make hil PROGRAM=... [MCU=...] [TERRAIN=...]). Simulated time is the one clock: each tick of the
program's rate the MuJoCo robot reads its sensors and sends them in a SENSORS frame, whose bytes
reach the firmware's UART at the line's rate (500000 baud: 320 cycles a byte at 16 MHz); the
firmware ticks on it (the generated C, as flashed) and sends its ACTUATORS frame back; the robot
applies the newest command it has at its next tick, as a servo controller sampling at the tick
rate does. The run is cycle-exact (tools/simavr_run.c -x) and as fast as simavr goes, not paced
to the wall clock. It prints the metrics `make sim` prints, the cycles of each program tick (min,
mean, max), any tick that overran its period or whose command came too late for the next tick,
and how the trajectory compares with the in-process runs (below).

With the round trip inside a tick, the command computed from the reading of tick i drives tick
i + 1: a link latency of one tick. `--check` also runs the in-process loop with exactly those
semantics (the host build of the same generated C ticked on the same readings, its command
applied a tick later, the safe posture before the first): the trajectories must be equal. The
in-process run of sim_harness (Episode.run) with latency_ms = one tick differs from both in its
first tick: it ticks the program twice on the first reading and drives tick 0 with the result,
where the robot's microcontroller has sent nothing yet; the program's state is then a tick ahead
for the rest of the run. Its distance from the HIL trajectory is reported too.
"""
from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time

import mujoco
import numpy as np

from . import metrics
from . import serial_proto as sp
from .loop import ANALOG_SLICES, BELLY_FORCE, FOOT_FORCE, Episode, Scenario, Trace, foot_gaps
from .controller import ControllerError
from .model import NLEGS
from .sensors import N_ANALOG
from .serial_robot import Remote, _scale, pack_sensors, sensor_fields

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
FREQ = 16000000
BUDGET_1KHZ = FREQ // 1000      # the cycles a tick may take at 1 kHz


def _tool(name: str):
    """tools/NAME.py (the firmware build and simavr runner), imported as the package it is."""
    import importlib
    if ROOT not in sys.path:
        sys.path.insert(0, ROOT)
    return importlib.import_module(f"tools.{name}")


class HilError(Exception):
    pass


class Firmware:
    """tools/simavr_run -x: the firmware, run a tick's cycles at a time."""

    def __init__(self, runner: str, elf: str, mcu: str):
        self.p = subprocess.Popen([runner, "-x", "-m", mcu, "-f", str(FREQ), elf], stdin=subprocess.PIPE,
                                  stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, bufsize=1)
        w = self.p.stdout.readline().split()
        while w and w[0] != "ready":             # simavr's "Loaded ..."; what the firmware sends at start
            w = self.p.stdout.readline().split()
        if not w or w[0] != "ready":
            self.p.kill()
            raise HilError(f"simavr_run -x did not start: {w} {self.p.stderr.read()}")
        self.cycle, self.byte_cycles = int(w[1]), int(w[2])

    def run(self, cycles: int, data: bytes) -> tuple[list, list]:
        """Feeds data, runs cycles; ([(cycle, frame bytes)], [(start, length)] of ticks)."""
        self.p.stdin.write(f"R {cycles} {data.hex() or '-'}\n")
        self.p.stdin.flush()
        frames, ticks = [], []
        for ln in self.p.stdout:
            w = ln.split()
            if w[0] == "t":
                frames.append((int(w[1]), bytes.fromhex(w[2])))
            elif w[0] == "k":
                ticks.append((int(w[1]), int(w[2])))
            elif w[0] == "d":
                self.cycle = int(w[1])
                return frames, ticks
        self.p.kill()
        raise HilError(f"simavr_run -x stopped: {self.p.stderr.read()}")

    def close(self) -> None:
        self.p.stdin.close()
        self.p.wait(timeout=30)


def _record(ep: Episode, n: int, brain) -> tuple[Trace, dict]:
    """The tick loop with a one-tick link: brain(i, reading) returns the command (alpha, beta, in
    0.1 degree) that drives tick i + 1, or None to keep the last; tick 0 drives the safe posture."""
    m, d, sens = ep.m, ep.d, ep.sensors
    sd = ep.v_sensordata
    SD = np.zeros((n, len(sd)))
    CT = np.zeros((n, len(ep.v_ctrl)))
    A = np.zeros((n, NLEGS), np.int16)
    B = np.zeros((n, NLEGS), np.int16)
    FB = np.zeros((n, N_ANALOG), np.int16)
    feet_site = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, f"foot{i}") for i in range(NLEGS)]
    FX = np.zeros((n, NLEGS, 3))
    cmd = brain.safe
    t0 = time.perf_counter()
    for i in range(n):
        r = sens.read_vec(d)
        for j, v in ep.sensor_faults:      # broken force sensors (faults.py), as Episode.tick reads them
            r[0][j] = v
        FB[i] = r[0]
        nxt = brain(i, r)
        a, b = cmd
        A[i], B[i] = a, b
        ep.servo(a, b)
        mujoco.mj_step(m, d, nstep=ep.nstep)
        SD[i] = sd
        CT[i] = ep.v_ctrl
        FX[i] = d.site_xpos[feet_site]
        if nxt is not None:
            cmd = nxt
    wall = time.perf_counter() - t0
    ap, aq = sens.adr_pos, sens.adr_quat
    feet, belly = SD[:, sens.adr_feet] > FOOT_FORCE, SD[:, sens.adr_belly] > BELLY_FORCE
    fb = FB[:, ANALOG_SLICES["force_beta"]]
    gap = foot_gaps(m, d, FX, feet, ep.spec.foot_radius)
    tr = Trace(brain.tick_hz, (np.arange(n) + 1) * ep.tick_dt, SD[:, ap:ap + 3], SD[:, aq:aq + 4], feet, belly,
               A, B, fb, terrain=ep.terrain, scenario=ep.sc, wall_s=wall, ctrl=CT, foot_gap=gap)
    return tr, {}


class FirmwareBrain:
    """The on-board firmware in simavr: each reading a SENSORS frame, the newest ACTUATORS frame
    that came within the tick the command for the next."""

    def __init__(self, fw: Firmware, manifest: dict, safe):
        self.fw, self.prog = fw, sp.Program.of(manifest)
        self.tick_hz = int(manifest["tick_hz"])
        self.period = FREQ // self.tick_hz
        self.fields = sensor_fields(manifest)
        acts = {f["name"]: f for f in manifest["actuators"]["fields"]}
        self.scale = (_scale(acts["alpha"]["type"]), _scale(acts["beta"]["type"]))
        self.safe = safe
        self.rx = sp.Rx(self.prog.max_frame + 8)
        self.cycles, self.late, self.overrun, self.acks = [], [], [], []
        self.round_trip = []

    def __call__(self, i: int, r):
        frame = sp.encode_frame(sp.SENSORS, i & 0xFFFF, pack_sensors(self.prog, self.fields, *r))
        start = self.fw.cycle
        frames, ticks = self.fw.run(self.period, frame)
        for _s, n in ticks:
            self.cycles.append(n)
            if n > self.period:
                self.overrun.append((i, n))
        out = None
        for cyc, raw in frames:
            for ftype, _seq, payload in self.rx.feed(raw):
                if ftype != sp.ACTUATORS:
                    continue
                ack, _flags, rec = self.prog.act_unpack(payload)
                self.acks.append(ack)
                self.round_trip.append(cyc + self.fw.byte_cycles - start)
                sa, sb = self.scale
                out = (np.asarray(rec["alpha"]) / sa, np.asarray(rec["beta"]) / sb)
        if out is None or self.acks[-1] != (i & 0xFFFF):
            self.late.append(i)       # no command from this reading within the tick
        return out


class HostBrain:
    """The same generated C built for this machine, ticked in process with the same one-tick link;
    with a manifest, it also keeps each reading as the SENSORS payload the firmware would get."""

    def __init__(self, ctrl, safe, manifest: dict | None = None):
        self.ctrl, self.safe, self.tick_hz = ctrl, safe, ctrl.tick_hz
        self.payloads = []
        if manifest is not None:
            self.prog, self.fields = sp.Program.of(manifest), sensor_fields(manifest)

    def __call__(self, i: int, r):
        if hasattr(self, "prog"):
            self.payloads.append(pack_sensors(self.prog, self.fields, *r))
        a, b = self.ctrl.tick_vec(*r)
        return np.array(a, float), np.array(b, float)


def closed_loop_readings(program: str, manifest: dict, scenario: Scenario, duration: float) -> tuple[list, Trace]:
    """The SENSORS payloads of the in-process loop with the one-tick link (HostBrain), one a tick:
    the readings the firmware gets in `make hil` (its trajectory and commands are this loop's to
    the bit, tests/firmware/test_hil.py), which bench/firmware.py replays into the firmware in
    simavr without the physics in between."""
    from .controller import load_program
    ctrl = load_program(program)
    brain = HostBrain(ctrl, tuple(np.array(v, float) for v in ctrl.safe()), manifest)
    ep = Episode(Remote(manifest, program), scenario)
    tr, _ = _record(ep, int(round(duration * int(manifest["tick_hz"]))), brain)
    return brain.payloads, tr


def run(program: str, mcu: str, scenario: Scenario, duration: float, out: str, check: bool = True,
        log=sys.stderr) -> dict:
    from .controller import load_program
    bt, fsim = _tool("build_target"), _tool("firmware_sim")
    why = fsim.missing()
    if why:
        raise HilError(why)
    try:
        elf = bt.build_firmware(program, os.path.join(out, "fw"), mcu)
    except bt.BuildError as e:
        raise HilError(str(e)) from None
    size = fsim.avr_size(elf)
    _c, manifest = bt.generate_c(program, os.path.join(out, "gen"))
    runner = fsim.build_runner(os.path.join(out, "simavr"))
    ref = load_program(program)
    safe = tuple(np.array(v, float) for v in ref.safe())
    fw = Firmware(runner, elf, mcu)
    ep = Episode(Remote(manifest, program), scenario)
    n = int(round(duration * int(manifest["tick_hz"])))
    brain = FirmwareBrain(fw, manifest, safe)
    t0 = time.perf_counter()
    tr, _ = _record(ep, n, brain)
    wall = time.perf_counter() - t0
    fw.close()
    cyc = np.array(brain.cycles)
    res = {"program": program, "mcu": mcu, "ticks": n, "firmware_ticks": len(cyc), "wall_s": wall,
           "flash": size["flash"], "ram": size["ram"], "byte_cycles": fw.byte_cycles, "period": brain.period,
           "cycles": {"min": int(cyc.min()), "mean": float(cyc.mean()), "max": int(cyc.max()),
                      "argmax": int(cyc.argmax()), "over_1khz": int((cyc > BUDGET_1KHZ).sum())},
           "round_trip": {"min": int(min(brain.round_trip)), "max": int(max(brain.round_trip))},
           "overrun": brain.overrun, "late": brain.late, "metrics": metrics.compute(tr), "trace": tr}
    if check:
        ctrl = load_program(program)
        ep2 = Episode(Remote(manifest, program), scenario)
        ref_tr, _ = _record(ep2, n, HostBrain(ctrl, safe))
        res["same_link_diff_m"] = float(np.abs(ref_tr.pos - tr.pos).max())
        res["same_link_commands_equal"] = bool((ref_tr.alpha == tr.alpha).all() and (ref_tr.beta == tr.beta).all())
        import dataclasses
        stock = Episode(load_program(program), dataclasses.replace(scenario, latency_ms=1000.0 / brain.tick_hz))
        st = stock.run(duration)
        res["episode_diff_m"] = float(np.abs(st.pos - tr.pos).max())
        res["episode_final_diff_m"] = float(np.linalg.norm(st.pos[-1, :2] - tr.pos[-1, :2]))
        res["episode_metrics"] = metrics.compute(st)
    return res


def report(res: dict) -> str:
    c, rt = res["cycles"], res["round_trip"]
    lines = [metrics.table(res["metrics"]),
             f"firmware: {res['program']} on the {res['mcu']}: flash {res['flash']} B, RAM {res['ram']} B; "
             f"{res['firmware_ticks']} ticks in simavr ({res['wall_s']:.1f} s wall)",
             f"cycles per tick: min {c['min']} mean {c['mean']:.0f} max {c['max']} (tick {c['argmax']}); "
             f"period {res['period']} at {FREQ // res['period']} Hz; over the 1 kHz budget of {BUDGET_1KHZ}: "
             f"{c['over_1khz']} ticks",
             f"round trip (reading sent to command received, {res['byte_cycles']} cycles a byte): "
             f"{rt['min']}..{rt['max']} cycles ({rt['max'] / FREQ * 1e3:.2f} ms at most)"]
    if res["overrun"]:
        lines.append(f"OVERRUN: {len(res['overrun'])} ticks took longer than their period: "
                     + ", ".join(f"tick {i}: {n}" for i, n in res["overrun"][:10]))
    else:
        lines.append("no tick overran its period")
    if res["late"]:
        lines.append(f"LATE: {len(res['late'])} ticks had no command from their reading by the next tick: "
                     f"{res['late'][:10]}")
    if "same_link_diff_m" in res:
        lines.append(f"vs in process, the same one-tick link: max |position difference| {res['same_link_diff_m']:.3g} m, "
                     f"commands {'equal' if res['same_link_commands_equal'] else 'DIFFERENT'}")
        lines.append(f"vs Episode.run with latency_ms = one tick: max |position difference| "
                     f"{res['episode_diff_m']:.3g} m, final {res['episode_final_diff_m'] * 100:.2f} cm apart "
                     f"(it ticks twice on the first reading: its program runs a tick ahead)")
    return "\n".join(lines)


def main(argv=None) -> int:
    from .terrain import parse_params
    ap = argparse.ArgumentParser(prog="python -m sim_harness.hil", description=__doc__.splitlines()[0])
    ap.add_argument("--program", default="controllers/walk.bl")
    ap.add_argument("--mcu", default="atmega2560")
    ap.add_argument("--terrain", default="flat")
    ap.add_argument("--terrain-params", default="", metavar="K=V,...")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--noise", type=float, default=0.0)
    ap.add_argument("--duration", type=float, default=20.0)
    ap.add_argument("--cmd-speed", type=int, default=100)
    ap.add_argument("--faults", default="", metavar="NAME=VALUE;...",
                    help="the robot's faults (sim_harness/faults.py), e.g. 'dead-force=LM;frozen-servo=RR:beta'")
    ap.add_argument("--no-check", action="store_true", help="skip the in-process runs to compare with")
    ap.add_argument("--out", default="out/hil")
    a = ap.parse_args(argv)
    from .faults import FaultError, Faults
    try:
        fl = Faults.parse(a.faults)
    except FaultError as e:
        print(f"error: --faults: {e}", file=sys.stderr)
        return 2
    if fl.extra_latency_ms:
        print("error: --faults: latency-ms has no place here: the link's delay is the firmware's own", file=sys.stderr)
        return 2
    sc = Scenario(a.terrain, parse_params(a.terrain_params), a.seed, a.noise, 0.0, (a.cmd_speed, 0, 0), faults=fl)
    print(f"hil: {a.program} on the {a.mcu} in simavr, {a.terrain} seed {a.seed}, {a.duration:g} s, "
          f"faults {fl.describe()}", file=sys.stderr)
    try:
        res = run(a.program, a.mcu, sc, a.duration, a.out, check=not a.no_check)
    except (HilError, ControllerError, OSError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    print(report(res))
    import json
    os.makedirs(a.out, exist_ok=True)
    keep = {k: v for k, v in res.items() if k != "trace"}
    with open(os.path.join(a.out, "hil.json"), "w") as f:
        json.dump(keep, f, indent=1, default=float)
    return 1 if res["overrun"] else 0


if __name__ == "__main__":
    sys.exit(main())
