#!/usr/bin/env python3
"""Flash, RAM and cycles per tick of a program's AVR firmware, from avr-size and simavr.

The cycles of P_tick come from simavr (GPIOR0 brackets each tick) over two input streams:
random readings of the robot's range (--ticks of them), and, for a program that drives
Genghis II (walk.bl), the closed loop: the readings of `make hil`'s loop on rough ground with
faults (sim_harness/hil.py, closed_loop_readings: the in-process loop with the one-tick link,
whose readings and commands are the firmware-in-the-loop run's to the bit), replayed into the
firmware. --profile names the functions the cycles of the longest tick went to."""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)
from tools import build_target, firmware_sim  # noqa: E402

BUDGET = 12800          # 80% of the 16000 cycles of a 1 kHz tick at 16 MHz (issue 16)
# the closed loop's faults: a dead force sensor (ForceCheck) and a leg that cannot move (LegCheck)
CLOSED_LOOP_FAULTS = "dead-force=LM;frozen-servo=RR:both"


def random_payloads(prog, ticks: int) -> list:
    import numpy as np
    rng = np.random.default_rng(0)   # readings of the robot's range: cycles may depend on them
    dt = prog.sensors.dtype()
    recs = np.frombuffer(rng.integers(0, 256, (ticks, dt.itemsize), dtype=np.uint8).tobytes(), dtype=dt).copy()
    for fld in prog.manifest["sensors"]["fields"]:
        t = fld["type"]
        while t["kind"] == "array":
            t = t["elem"]
        if t["kind"] == "bool":
            recs[fld["name"]] &= 1
    return [prog.sensors.pack(r) for r in recs]


def profile_table(elf: str, prof: str, top: int) -> list:
    """(cycles in the longest tick, cycles over the run, function) for the top functions: each
    address counted at the symbol it lies in (avr-nm)."""
    import bisect
    p = subprocess.run(["avr-nm", "-C", "--defined-only", "-n", "-S", elf], capture_output=True, text=True, check=True)
    syms = []
    for ln in p.stdout.splitlines():
        w = ln.split()
        if len(w) == 4 and w[2] in "tTwW":
            syms.append((int(w[0], 16), int(w[1], 16), w[3]))
    starts = [s[0] for s in syms]
    by: dict = {}
    with open(prof) as f:
        for ln in f:
            pc, every, worst = ln.split()
            pc = int(pc, 16)
            k = bisect.bisect_right(starts, pc) - 1
            name = syms[k][2] if k >= 0 and pc < syms[k][0] + max(syms[k][1], 2) else f"0x{pc:x}"
            a, b = by.get(name, (0, 0))
            by[name] = (a + int(worst), b + int(every))
    return sorted(((w, e, n) for n, (w, e) in by.items()), reverse=True)[:top]


def cycles_of(runner, elf, mcu, prog, payloads, label: str, profile: int, tmp: str) -> dict:
    import numpy as np
    fsim = firmware_sim
    prof = os.path.join(tmp, f"{label}.prof") if profile else None
    got = fsim.run(runner, elf, mcu, prog, payloads, profile=prof)
    cyc = np.array(got["cycles"])
    if len(cyc) != len(payloads):
        raise SystemExit(f"bench/firmware.py: {label}: {len(cyc)} ticks for {len(payloads)} readings")
    res = {"ticks": len(cyc), "cycles_min": int(cyc.min()), "cycles_mean": float(cyc.mean()),
           "cycles_max": int(cyc.max()), "argmax": int(cyc.argmax()), "over_budget": int((cyc > BUDGET).sum())}
    if prof:
        res["profile"] = profile_table(elf, prof, profile)
    return res


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="bench/firmware.py", description=__doc__.splitlines()[0])
    ap.add_argument("--program", default="controllers/tripod.bl")
    ap.add_argument("--mcu", default="atmega328p")
    ap.add_argument("--ticks", type=int, default=200, help="random readings (0: none)")
    ap.add_argument("--closed-loop", type=float, default=None, metavar="SECONDS",
                    help="simulated seconds of the closed loop (default 20 for a program of Genghis II's "
                         "servos, 0: none)")
    ap.add_argument("--terrain", default="rough")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--faults", default=CLOSED_LOOP_FAULTS, help=f"(sim_harness/faults.py; default {CLOSED_LOOP_FAULTS})")
    ap.add_argument("--profile", type=int, default=0, metavar="N", help="print the N functions of most cycles")
    ap.add_argument("--json", default=None, help="also write the figures here")
    ap.add_argument("--out", default=None, help="build here (default build/firmware/STEM)")
    ap.add_argument("-D", dest="defines", action="append", default=[], metavar="NAME[=VALUE]",
                    help="a macro for the compiler, e.g. -D BL_UNROLL=1")
    a = ap.parse_args(argv)
    fsim, bt = firmware_sim, build_target
    why = fsim.missing()
    if why:
        print(f"bench/firmware.py: skipped: {why}", file=sys.stderr)
        return 0
    from sim_harness import serial_proto as sp
    from sim_harness.engine import Steps
    stem = os.path.splitext(os.path.basename(a.program))[0]
    out = a.out or os.path.join(ROOT, "build", "firmware", stem)
    steps = Steps(3 if a.ticks else 2, "firmware")
    steps.start(f"avr-gcc {a.program} for the {a.mcu}")
    elf = bt.build_firmware(a.program, out, a.mcu, extra=[f"-D{d}" for d in a.defines])
    name = os.path.basename(elf)[:-len(f"-{a.mcu}.elf")]
    with open(os.path.join(out, f"{name}.manifest.json")) as f:
        manifest = json.load(f)
    prog = sp.Program.of(manifest)
    acts = {f["name"] for f in manifest["actuators"]["fields"]}
    loop_s = a.closed_loop if a.closed_loop is not None else (20.0 if {"alpha", "beta"} <= acts else 0.0)
    steps.total = 1 + bool(a.ticks) + bool(loop_s)
    size = fsim.avr_size(elf)
    res = {"program": a.program, "mcu": a.mcu, "elf": os.path.relpath(elf, ROOT), **size, "tick_hz": prog.tick_hz}
    print(f"firmware {res['elf']} ({a.mcu}, 16 MHz): flash {size['flash']} B (text {size['text']} + data "
          f"{size['data']}), RAM {size['ram']} B (data + bss {size['bss']}) static")
    worst = 0
    with tempfile.TemporaryDirectory() as tmp:
        runner = fsim.build_runner(tmp)
        if a.ticks:
            steps.start(f"{a.ticks} ticks of random readings in simavr")
            r = cycles_of(runner, elf, a.mcu, prog, random_payloads(prog, a.ticks), "random", a.profile, tmp)
            res["random"] = r
            worst = max(worst, r["cycles_max"])
            print(f"  P_tick over {r['ticks']} random readings (simavr cycles): min {r['cycles_min']}, "
                  f"mean {r['cycles_mean']:.0f}, max {r['cycles_max']}")
        if loop_s:
            steps.start(f"{loop_s:g} s of the closed loop ({a.terrain}, faults {a.faults}) and its ticks in simavr")
            from sim_harness.faults import Faults
            from sim_harness.hil import closed_loop_readings
            from sim_harness.loop import Scenario
            sc = Scenario(a.terrain, {}, a.seed, 0.0, 0.0, (100, 0, 0), faults=Faults.parse(a.faults))
            payloads, tr = closed_loop_readings(a.program, manifest, sc, loop_s)
            r = cycles_of(runner, elf, a.mcu, prog, payloads, "closed", a.profile, tmp)
            r.update(terrain=a.terrain, seed=a.seed, faults=sc.faults.describe(), seconds=loop_s,
                     forward_m=float(tr.pos[-1, 0] - tr.pos[0, 0]))
            res["closed_loop"] = r
            worst = max(worst, r["cycles_max"])
            print(f"  P_tick over the closed loop ({loop_s:g} s, {r['ticks']} ticks, {a.terrain} seed {a.seed}, "
                  f"faults {r['faults']}; the robot went {100 * r['forward_m']:.1f} cm): min {r['cycles_min']}, "
                  f"mean {r['cycles_mean']:.0f}, max {r['cycles_max']} (tick {r['argmax']}); "
                  f"{r['over_budget']} ticks over {BUDGET}")
    for key in ("random", "closed_loop"):
        for w, e, fn in res.get(key, {}).get("profile", []):
            print(f"    {key}: {w:6d} cycles in its longest tick, {e:10d} in all: {fn}")
    measured = "random" in res or "closed_loop" in res
    res["cycles_max"] = worst if measured else None
    res["cpu_at_tick_hz"] = worst * prog.tick_hz / 16e6 if measured else None

    def verdict(ok: bool) -> str:
        return ("ok" if ok else "OVER") if measured else "not measured (no ticks run)"
    if measured:
        print(f"  {100 * res['cpu_at_tick_hz']:.1f}% of the CPU at {prog.tick_hz} Hz at most")
    print(f"  targets: flash <= 32768 B {'ok' if size['flash'] <= 32768 else 'OVER'}, "
          f"tick < 16000 cycles (1 kHz) {verdict(worst < 16000)}, "
          f"with a 20% margin < {BUDGET} {verdict(worst < BUDGET)}")
    if a.json:
        for key in ("random", "closed_loop"):
            res.get(key, {}).pop("profile", None)
        with open(a.json, "w") as f:
            json.dump(res, f, indent=1, sort_keys=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
