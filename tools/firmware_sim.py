#!/usr/bin/env python3
"""Run a firmware .elf in simavr on a sequence of sensor payloads: its actuator frames and each tick's cycles."""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)
from sim_harness import serial_proto as sp  # noqa: E402


class SimError(Exception):
    pass


def missing() -> str | None:
    """Why the firmware cannot be built and simulated here, or None."""
    for tool, pkg in (("avr-gcc", "gcc-avr avr-libc"), ("avr-objcopy", "binutils-avr")):
        if not shutil.which(tool):
            return f"{tool} is not installed (apt-get install -y --no-install-recommends {pkg})"
    if not os.path.exists("/usr/include/simavr/sim_avr.h"):
        return "libsimavr-dev is not installed (apt-get install -y --no-install-recommends libsimavr-dev)"
    return None


def build_runner(out: str) -> str:
    exe = os.path.join(out, "simavr_run")
    src = os.path.join(ROOT, "tools", "simavr_run.c")
    if os.path.exists(exe) and os.path.getmtime(exe) >= os.path.getmtime(src):
        return exe
    os.makedirs(out, exist_ok=True)
    p = subprocess.run([os.environ.get("CC", "cc"), "-O2", "-Wall", "-Wextra", src, "-lsimavr", "-o", exe],
                       capture_output=True, text=True)
    if p.returncode != 0:
        raise SimError(f"building simavr_run failed:\n{p.stderr}")
    return exe


def run(runner: str, elf: str, mcu: str, prog: sp.Program, payloads: list, timeout: float = 120.0) -> dict:
    """A hello, then one SENSORS frame a payload (seq = index). Returns hello, acts, acks, cycles, counters."""
    frames = [sp.encode_frame(sp.HELLO, 0, prog.hello(sp.ROLE_CONTROLLER))]
    frames += [sp.encode_frame(sp.SENSORS, k & 0xFFFF, p) for k, p in enumerate(payloads)]
    with tempfile.TemporaryDirectory(prefix="blc-simavr-") as tmp:
        fin, fout = os.path.join(tmp, "in.bin"), os.path.join(tmp, "out.bin")
        with open(fin, "wb") as f:
            f.write(b"".join(frames))
        p = subprocess.run([runner, "-m", mcu, "-f", "16000000", elf, fin, fout], capture_output=True, text=True,
                           timeout=timeout)
        if p.returncode != 0:
            raise SimError(f"simavr_run failed (exit {p.returncode}): {p.stderr.strip()}")
        with open(fout, "rb") as f:
            data = f.read()
    rx = sp.Rx(prog.max_frame + 8)
    out = {"hello": None, "acts": [], "acks": [], "cycles": [], "counters": rx.count}
    for ftype, _seq, payload in rx.feed(data):
        if ftype == sp.HELLO:
            out["hello"] = payload
        elif ftype == sp.ACTUATORS:
            out["acks"].append(payload[0] | (payload[1] << 8))
            out["acts"].append(bytes(payload[sp.ACT_PREFIX:]))
    out["cycles"] = [int(ln.split()[1]) for ln in p.stdout.splitlines() if ln.startswith("tick ")]
    return out


def avr_size(elf: str) -> dict:
    """Flash (text + data) and RAM (data + bss) in bytes, from avr-size."""
    p = subprocess.run(["avr-size", elf], capture_output=True, text=True, check=True)
    text, data, bss = (int(x) for x in p.stdout.splitlines()[1].split()[:3])
    return {"text": text, "data": data, "bss": bss, "flash": text + data, "ram": data + bss}
