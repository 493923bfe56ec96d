#!/usr/bin/env python3
"""Flash, RAM and cycles per tick of a program's AVR firmware, from avr-size and simavr."""
from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)
from tools import build_target, firmware_sim  # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="bench/firmware.py", description=__doc__)
    ap.add_argument("--program", default="controllers/tripod.bl")
    ap.add_argument("--mcu", default="atmega328p")
    ap.add_argument("--ticks", type=int, default=200)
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
    import numpy as np

    from sim_harness import serial_proto as sp
    from sim_harness.engine import Steps
    steps = Steps(2, "firmware")
    stem = os.path.splitext(os.path.basename(a.program))[0]
    out = a.out or os.path.join(ROOT, "build", "firmware", stem)
    steps.start(f"avr-gcc {a.program} for the {a.mcu}")
    elf = bt.build_firmware(a.program, out, a.mcu, extra=[f"-D{d}" for d in a.defines])
    name = os.path.basename(elf)[:-len(f"-{a.mcu}.elf")]
    with open(os.path.join(out, f"{name}.manifest.json")) as f:
        prog = sp.Program.of(json.load(f))
    rng = np.random.default_rng(0)   # readings of the robot's range: cycles may depend on them
    dt = prog.sensors.dtype()
    recs = np.frombuffer(rng.integers(0, 256, (a.ticks, dt.itemsize), dtype=np.uint8).tobytes(), dtype=dt).copy()
    for fld in prog.manifest["sensors"]["fields"]:
        t = fld["type"]
        while t["kind"] == "array":
            t = t["elem"]
        if t["kind"] == "bool":
            recs[fld["name"]] &= 1
    steps.start(f"{a.ticks} ticks in simavr")
    with tempfile.TemporaryDirectory() as tmp:
        runner = fsim.build_runner(tmp)
        got = fsim.run(runner, elf, a.mcu, prog, [prog.sensors.pack(r) for r in recs])
    size = fsim.avr_size(elf)
    cyc = np.array(got["cycles"])
    res = {"program": a.program, "mcu": a.mcu, "elf": os.path.relpath(elf, ROOT), **size,
           "ticks": len(cyc), "cycles_min": int(cyc.min()), "cycles_mean": float(cyc.mean()),
           "cycles_max": int(cyc.max()), "tick_hz": prog.tick_hz,
           "cpu_at_tick_hz": float(cyc.max() * prog.tick_hz / 16e6)}
    print(f"firmware {res['elf']} ({a.mcu}, 16 MHz): flash {size['flash']} B (text {size['text']} + data "
          f"{size['data']}), RAM {size['ram']} B (data + bss {size['bss']}) static")
    print(f"  P_tick over {len(cyc)} ticks (simavr cycles): min {res['cycles_min']}, mean {res['cycles_mean']:.0f}, "
          f"max {res['cycles_max']}; {100 * res['cpu_at_tick_hz']:.1f}% of the CPU at {prog.tick_hz} Hz")
    print(f"  targets: flash <= 32768 B {'ok' if size['flash'] <= 32768 else 'OVER'}, "
          f"tick < 16000 cycles (1 kHz) {'ok' if res['cycles_max'] < 16000 else 'OVER'}")
    if a.json:
        with open(a.json, "w") as f:
            json.dump(res, f, indent=1, sort_keys=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
