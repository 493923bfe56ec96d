"""`make fuzz`: random programs (tests/fuzz/gen.py), each compiled by blc, built warning-free by
gcc -O0, gcc -O2, clang and tcc, and ticked beside the reference interpreter on random sensors
and parameter changes; every actuator of every tick must agree. Every --avr-every'th program
that the firmware can carry (no f64; 31 Hz .. 5 kHz) also runs as the on-board AVR firmware
(avr-gcc -Os -flto, ATmega2560) in simavr, one SENSORS frame a tick, with random parameters
compiled in; every --san-every'th runs under clang's AddressSanitizer and
UndefinedBehaviorSanitizer on random sensor and parameter bytes. Runs for --time seconds and
prints what it covered; a failing program is saved in --out with what went wrong.

    python tools/fuzz.py --time 1800 [--seed 0] [--ticks 300] [--avr-every 5] [--san-every 8]
                         [--floats F] [--out out/fuzz]

A share F of the programs (--floats, default 0.25; 1 for all) have float values too: half of
them f32 and f64, half f32 alone (which the AVR sample then takes: avr-gcc's double is binary32,
docs/language.md section 5.5).
"""
from __future__ import annotations

import argparse
import collections
import json
import os
import random
import re
import sys
import tempfile
import time
import traceback

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from blc.binding import BuildError  # noqa: E402
from blc.driver import compile_ir  # noqa: E402
from tests.fuzz.diff import (Mismatch, available, avr_missing, build, run_avr,  # noqa: E402
                             run_diff, sanitize, sanitizers_missing)
from tests.fuzz.gen import program  # noqa: E402
from tools.build_target import BuildError as FirmwareError  # noqa: E402


def avr_fits(prog, text: str) -> bool:
    """The on-board firmware carries the program: its Timer1 ticks at 31 Hz .. 5 kHz, and the
    program has no f64 (avr-gcc's double is binary32: docs/language.md, section 5.5)."""
    return 31 <= prog.hz <= 5000 and re.search(r"\bf64\b", text) is None


def float_mode(seed: int, share: float):
    """The generator's floats for a seed: False, True (f32 and f64) or "f32"."""
    if random.Random(seed * 7919 + 1).random() >= share:
        return False
    return "f32" if seed % 2 else True


def one(seed: int, ticks: int, work: str, floats, avr: bool = False, san: bool = False):
    """(outcome, ticks run, detail, extra) for the program of one seed; extra counts the AVR's
    and the sanitizers' part."""
    text = program(seed, floats=floats)
    d = os.path.join(work, f"s{seed}")
    os.makedirs(d, exist_ok=True)
    path = os.path.join(d, "fz.bl")
    with open(path, "w") as f:
        f.write(text)
    extra = {}
    try:
        prog, rep = compile_ir(path)
    except Exception:
        return "blc crashed", 0, traceback.format_exc(), extra
    if prog is None:
        return "rejected", 0, rep.render(), extra
    try:
        prog, ctrls = build(path, d)
    except BuildError as e:
        return "C not warning-free", 0, str(e)[-3000:], extra
    try:
        n = run_diff(prog, ctrls, ticks, random.Random(seed))
    except Mismatch as e:
        return "mismatch", 0, str(e), extra
    except Exception:
        return "interpreter crashed", 0, traceback.format_exc(), extra
    extra["avr_fits"] = avr_fits(prog, text)
    if avr and extra["avr_fits"]:
        try:
            extra["avr_ticks"] = run_avr(path, prog, d, ticks, random.Random(seed + 1))
        except Mismatch as e:
            return "avr mismatch", n, str(e), extra
        except FirmwareError as e:
            return "avr build failed", n, str(e)[-3000:], extra
    if san:
        try:
            extra["san_ticks"] = sanitize(path, prog, d, 5000, seed)
        except Mismatch as e:
            return "sanitizer report", n, str(e), extra
    return "agree", n, "", extra


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--time", type=float, default=60.0, help="seconds to run")
    ap.add_argument("--seed", type=int, default=None, help="first seed (default: from the clock)")
    ap.add_argument("--count", type=int, default=None, help="stop after this many programs")
    ap.add_argument("--ticks", type=int, default=300, help="ticks per program")
    ap.add_argument("--floats", type=float, default=0.25, metavar="F",
                    help="the share of programs with float values too (default 0.25)")
    ap.add_argument("--avr-every", type=int, default=5, metavar="N",
                    help="every Nth program the firmware carries runs on the AVR too (0: none)")
    ap.add_argument("--san-every", type=int, default=8, metavar="N",
                    help="every Nth program runs under ASan+UBSan too (0: none)")
    ap.add_argument("--out", default=os.path.join(ROOT, "out", "fuzz"),
                    help="where failing programs are saved")
    args = ap.parse_args(argv)
    seed = args.seed if args.seed is not None else int(time.time()) % 1_000_000 * 1000
    first = seed
    start = time.time()
    counts: collections.Counter = collections.Counter()
    ticks = 0
    found = []
    avr_ok = args.avr_every > 0 and avr_missing() is None
    san_ok = args.san_every > 0 and sanitizers_missing() is None
    avr_programs = avr_ticks = san_programs = san_ticks = 0
    eligible = nfloat = 0
    with tempfile.TemporaryDirectory(prefix="blc-fuzz-") as work:
        while time.time() - start < args.time and (args.count is None
                                                   or sum(counts.values()) < args.count):
            k = sum(counts.values())
            outcome, n, detail, extra = one(
                seed, args.ticks, work, float_mode(seed, args.floats),
                avr=avr_ok and eligible % max(1, args.avr_every) == 0,
                san=san_ok and k % max(1, args.san_every) == 0)
            counts[outcome] += 1
            ticks += n
            nfloat += 1 if float_mode(seed, args.floats) else 0
            if "avr_ticks" in extra or outcome.startswith("avr"):
                avr_programs += 1
                avr_ticks += extra.get("avr_ticks", 0)
            eligible += 1 if extra.get("avr_fits") else 0
            if "san_ticks" in extra or outcome == "sanitizer report":
                san_programs += 1
                san_ticks += extra.get("san_ticks", 0)
            if outcome not in ("agree", "rejected") or (outcome == "rejected"
                                                         and counts[outcome] <= 3):
                os.makedirs(args.out, exist_ok=True)
                base = os.path.join(args.out, f"{outcome.replace(' ', '_')}-{seed}")
                with open(base + ".bl", "w") as f:
                    f.write(program(seed, floats=float_mode(seed, args.floats)))
                with open(base + ".txt", "w") as f:
                    f.write(detail)
                if outcome != "rejected":
                    found.append((seed, outcome, detail.splitlines()[-1] if detail else ""))
                    print(f"seed {seed}: {outcome}: {detail.splitlines()[-1][:200]}",
                          flush=True)
            seed += 1
    took = time.time() - start
    compilers = [f"{cc} {' '.join(fl)}".strip() for cc, fl in available()]
    mismatches = sum(v for k, v in counts.items() if "mismatch" in k)
    summary = {"seconds": round(took), "first_seed": first, "programs": sum(counts.values()),
               "float_programs": nfloat, "outcomes": dict(counts), "ticks_compared": ticks,
               "builds_per_program": compilers,
               "avr": {"programs": avr_programs, "ticks_compared": avr_ticks,
                       "build": "avr-gcc -Os -flto, atmega2560, simavr" if avr_ok else
                       f"not run: {avr_missing() if args.avr_every else '--avr-every 0'}"},
               "sanitizers": {"programs": san_programs, "ticks": san_ticks,
                              "build": "clang -O1 -fsanitize=address,undefined" if san_ok else
                              f"not run: {sanitizers_missing() if args.san_every else '--san-every 0'}"},
               "mismatches": mismatches,
               "findings": [{"seed": s, "kind": k, "detail": d} for s, k, d in found]}
    print(json.dumps(summary, indent=1))
    print(f"make fuzz: {summary['programs']} programs in {round(took)} s (seeds {first}.."
          f"{seed - 1}; {nfloat} with floats), {counts['agree']} agree; "
          f"{ticks} ticks compared with the interpreter on each of {len(compilers)} builds "
          f"({', '.join(compilers)}); AVR sample {avr_programs} programs, {avr_ticks} ticks; "
          f"ASan+UBSan {san_programs} programs, {san_ticks} ticks; {mismatches} mismatches, "
          f"{len(found)} findings", flush=True)
    return 1 if found else 0


if __name__ == "__main__":
    sys.exit(main())
