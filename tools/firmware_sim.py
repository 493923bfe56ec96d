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


def run(runner: str, elf: str, mcu: str, prog: sp.Program, payloads: list, timeout: float = 600.0,
        profile: str | None = None) -> dict:
    """A hello, then one SENSORS frame a payload (seq = index). Returns hello, acts, acks, cycles, counters.
    profile: a file for the cycles of each instruction address inside the ticks (simavr_run -P)."""
    frames = [sp.encode_frame(sp.HELLO, 0, prog.hello(sp.ROLE_CONTROLLER))]
    frames += [sp.encode_frame(sp.SENSORS, k & 0xFFFF, p) for k, p in enumerate(payloads)]
    with tempfile.TemporaryDirectory(prefix="blc-simavr-") as tmp:
        fin, fout = os.path.join(tmp, "in.bin"), os.path.join(tmp, "out.bin")
        with open(fin, "wb") as f:
            f.write(b"".join(frames))
        p = subprocess.run([runner, "-m", mcu, "-f", "16000000"] + (["-P", profile] if profile else []) + [elf, fin, fout],
                           capture_output=True, text=True,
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


# --- the robot on a pty: firmware in simavr in real time, driven by blc-host -----------------------

SERVO_PINS = {   # servo channel k (alpha 0..5, beta 0..5) -> (port, bit), per board header
    "default": [("D", 2 + k) for k in range(6)] + [("B", k) for k in range(6)],
    "mega": [("A", k) for k in range(6)] + [("C", k) for k in range(6)],
}


def servo_us(tenth_deg: int) -> int:
    """The documented mapping: 1500 us + 0.556 us per 0.1 degree (C's truncating 5/9), 500..2500 us."""
    v = int(tenth_deg) * 5
    us = 1500 + (abs(v) // 9) * (1 if v >= 0 else -1)
    return min(2500, max(500, us))


class PtyFirmware:
    """tools/simavr_run -p: the firmware's UART on a pty (.path), paced to the wall clock; .finish() -> log."""

    def __init__(self, runner: str, elf: str | None, log: str, mcu: str = "atmega328p", seconds: float = 4.0,
                 adc: dict | None = None, boot: str | None = None, dump: str | None = None):
        """boot: a bootloader's .hex (simavr_run -b: the chip starts in it, at the first byte from the
        pty; elf may then be None, an erased flash); dump: the whole flash written there at the end."""
        args = [runner, "-p", "-m", mcu, "-f", "16000000", "-s", str(seconds), "-l", log]
        for ch, count in (adc or {}).items():
            args += ["-a", f"{ch}={count}"]
        if boot:
            args += ["-b", boot]
        if dump:
            args += ["-d", dump]
        self.log = log
        self.p = subprocess.Popen(args + ([elf] if elf else []), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                  text=True)
        self.path = self.p.stdout.readline().strip()
        if not self.path.startswith("/dev/"):
            self.p.kill()
            raise SimError(f"simavr_run -p printed no pty: {self.path!r} {self.p.stderr.read()}")

    def finish(self, timeout: float = 60.0, stop: bool = False) -> "SimLog":
        """The log, once the simulated seconds are done (or at once, with stop: SIGTERM)."""
        if stop:
            self.p.terminate()
        _o, err = self.p.communicate(timeout=timeout)
        if self.p.returncode != 0:
            raise SimError(f"simavr_run -p failed (exit {self.p.returncode}): {err.strip()}")
        self.stderr = err
        return SimLog(self.log)


class SimLog:
    """simavr_run -p's event log: frames each way and pin edges, each with its cycle."""

    def __init__(self, path: str):
        self.rx, self.tx, self.ticks = [], [], []
        self.edges = {}
        for ln in open(path):
            w = ln.split()
            if w[0] in ("rx", "tx"):
                (self.rx if w[0] == "rx" else self.tx).append((int(w[1]), bytes.fromhex(w[2])))
            elif w[0] == "pin":
                self.edges.setdefault((w[2], int(w[3])), []).append((int(w[1]), int(w[4])))
            elif w[0] == "tick":
                self.ticks.append((int(w[1]), int(w[2])))

    @staticmethod
    def frames(raw: list, cap: int = 4096) -> list:
        """(cycle, type, seq, payload) of each good frame in a list of (cycle, on-wire bytes)."""
        out = []
        for cyc, data in raw:
            rx = sp.Rx(cap)
            out += [(cyc, t, s, p) for t, s, p in rx.feed(data)]
        return out

    def pulses(self, port: str, bit: int, freq: int = 16000000) -> list:
        """(start cycle, width in us) of each high pulse on a pin."""
        e = self.edges.get((port, bit), [])
        return [(a[0], (b[0] - a[0]) * 1e6 / freq) for a, b in zip(e, e[1:]) if a[1] == 1 and b[1] == 0]


def wait_lines(path: str, n: int, timeout: float = 30.0, what: str = "") -> int:
    """Waits until a file (a blc-host trace, written as it goes) has n lines; returns how many."""
    import time
    t = time.monotonic() + timeout
    while time.monotonic() < t:
        try:
            with open(path) as f:
                k = sum(1 for w in f if w.startswith(what))
        except OSError:
            k = 0
        if k >= n:
            return k
        time.sleep(0.05)
    raise SimError(f"{path}: fewer than {n} lines {what!r} after {timeout} s")
