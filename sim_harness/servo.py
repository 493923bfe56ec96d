"""servo.c built once into build/sim/ and installed as MuJoCo's control callback (mjcb_control):
the servos' control law runs inside mj_step at every physics step, in C."""
from __future__ import annotations

import ctypes
import hashlib
import os
import subprocess

import mujoco

from .model import SERVO_MAGIC, SERVO_NUSER, ModelError

HERE = os.path.dirname(os.path.abspath(__file__))
SRC = os.path.join(HERE, "servo.c")
# build/sim/ of a checkout; an installed sim_harness builds into the user's cache (controller.BUILD)
BUILD = (os.path.join(os.path.dirname(HERE), "build", "sim")
         if os.path.isfile(os.path.join(os.path.dirname(HERE), "pyproject.toml"))
         else os.path.join(os.environ.get("XDG_CACHE_HOME") or os.path.expanduser("~/.cache"),
                           "blc", "sim"))
INCLUDE = os.path.join(os.path.dirname(os.path.abspath(mujoco.__file__)), "include")

_LIB = None


def build(src: str = SRC, name: str = "servo", flags=(), libs=()) -> str:
    """A C file of sim_harness/ built once into build/sim/<name>-<hash>/lib<name>.so (the hash of
    the source, the compiler, its flags and MuJoCo's version), with MuJoCo's headers."""
    cc = os.environ.get("CC", "cc")
    flags = ["-O2", "-std=c99", "-fPIC", "-shared", "-I", INCLUDE] + list(flags)
    h = hashlib.sha256()
    with open(src, "rb") as f:
        h.update(f.read())
    h.update((" ".join([cc] + flags + list(libs)) + mujoco.__version__).encode())
    lib = "libgenghis_servo.so" if name == "servo" else f"libgenghis_{name}.so"
    out = os.path.join(BUILD, f"{name}-{h.hexdigest()[:16]}", lib)
    if os.path.exists(out):
        return out
    os.makedirs(os.path.dirname(out), exist_ok=True)
    tmp = out + f".tmp{os.getpid()}"
    p = subprocess.run([cc] + flags + [src, "-o", tmp] + list(libs), capture_output=True, text=True)
    if p.returncode != 0:
        raise ModelError(f"building sim_harness/{os.path.basename(src)} failed:\n{(p.stderr or p.stdout).rstrip()}")
    os.replace(tmp, out)
    return out


def _build() -> str:
    return build()


def drives(m: mujoco.MjModel, actuator_ids) -> bool:
    """Whether servo.c drives these actuators (the generated model's), not a hand-written model's
    own actuators."""
    if m.nuser_actuator < SERVO_NUSER or m.nuserdata < 2 * len(actuator_ids):
        return False
    return bool((m.actuator_user[actuator_ids, 0] == SERVO_MAGIC).all())


def install() -> None:
    """Make servo.c's genghis_servo_step MuJoCo's control callback in this process (once)."""
    global _LIB
    if _LIB is not None:
        return
    lib = ctypes.CDLL(_build())
    fn = lib.genghis_servo_step
    mujoco.set_mjcb_control(fn)
    _LIB = lib
