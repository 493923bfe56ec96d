"""MuJoCo readings turned into Genghis II's sensor values in the robot's ADC units, with noise.

Units and ranges (those of stdlib_bl/genghis.bl; a robot's 10-bit ADC gives 0..1023):
- force_alpha, force_beta [i16; 6]: servo torque, 1 count = 1 mN m, clipped to -1023..1023.
  The reading is the torque the servo applies (the motor current of a real servo). beta is
  positive when the leg holds the body up: a stance leg reads about +100..+300, a swing leg
  about 0. alpha is positive when the foot is pushed backwards.
- whisker [bool; 2]: the whisker is touched or bent more than WHISKER_BEND rad from rest.
- belly bool: the underside touches something with more than BELLY_FORCE newtons.
- ir [u16; 4]: 1023 * IR_NEAR / distance, saturating at 1023 under IR_NEAR; 0 when nothing
  is within the sensor's range (RobotSpec.ir_range, 0.8 m: 64 counts at the far end).
  distance = IR_NEAR * 1023 / counts.
- pyro [u16; 5]: heat in view, 1023 * sum(strength * cos^2(angle off axis) / (1 + (d / 0.5 m)^2)),
  clipped to 0..1023 (a source of strength 1 on axis, 0.5 m away, reads about 511).
- incline i16: pitch in 0.1 degree, positive nose up, from the accelerometer (atan2(ax, az))
  through a first-order low pass of INCLINE_TAU seconds, as a pendulum inclinometer behaves.
- cmd_speed, cmd_turn, cmd_gait: the scenario's commands, passed through.
Ground truth (pose, foot contacts) is read by `truth`, for metrics only.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from .model import NLEGS, ModelError, RobotSpec

WHISKER_BEND = 0.12     # rad from the rest pose
WHISKER_FORCE = 0.02    # N
BELLY_FORCE = 0.5       # N
FOOT_FORCE = 0.05       # N, ground truth: a foot in contact
IR_NEAR = 0.05          # m
INCLINE_TAU = 0.15      # s
PYRO_D0 = 0.5           # m


@dataclass(frozen=True)
class Noise:
    """Gaussian noise, in counts, on each analog sensor; flip probability per tick on switches.

    `Noise.scaled(n)` is the default profile times n: n = 1 is about what the robot's sensors
    gave (the paper calls its force sensors imperfect), n = 0 is noiseless.
    """
    force: float = 0.0
    ir: float = 0.0
    pyro: float = 0.0
    incline: float = 0.0
    switch_flip: float = 0.0

    @classmethod
    def scaled(cls, n: float) -> "Noise":
        return cls(force=20.0 * n, ir=8.0 * n, pyro=8.0 * n, incline=5.0 * n, switch_flip=0.002 * n)


SENSOR_SHAPES = {   # name -> (numpy dtype of the robot's value, count or None for a scalar)
    "force_alpha": (np.int16, NLEGS), "force_beta": (np.int16, NLEGS),
    "whisker": (np.bool_, 2), "belly": (np.bool_, None), "ir": (np.uint16, 4),
    "pyro": (np.uint16, 5), "incline": (np.int16, None),
    "cmd_speed": (np.int16, None), "cmd_turn": (np.int16, None), "cmd_gait": (np.uint8, None),
}


def _ids(m, obj, names):
    out = []
    for n in names:
        i = mujoco.mj_name2id(m, obj, n)
        if i < 0:
            raise ModelError(f"model lacks {mujoco.mjtObj(obj).name[6:].lower()} `{n}`")
        out.append(i)
    return np.array(out, dtype=np.int64)


def _sensor_adr(m, names):
    ids = _ids(m, mujoco.mjtObj.mjOBJ_SENSOR, names)
    return m.sensor_adr[ids]


class Sensors:
    """Reads the robot's sensors from one MjData each tick."""

    def __init__(self, m: mujoco.MjModel, spec: RobotSpec, heat_sources=(), noise: Noise = Noise(),
                 seed: int = 0, tick_dt: float = 0.01, commands=(0, 0, 0)):
        self.m, self.spec, self.noise = m, spec, noise
        self.rng = np.random.default_rng([seed, 0x5E45])
        self.tick_dt = tick_dt
        self.commands = tuple(int(c) for c in commands)
        A = mujoco.mjtObj.mjOBJ_ACTUATOR
        self.act_alpha = _ids(m, A, [f"alpha{i}" for i in range(NLEGS)])
        self.act_beta = _ids(m, A, [f"beta{i}" for i in range(NLEGS)])
        self.adr_ir = _sensor_adr(m, [f"ir{k}" for k in range(4)])
        self.adr_whisker = _sensor_adr(m, [f"whisker{k}" for k in range(2)])
        self.adr_feet = _sensor_adr(m, [f"foot{i}" for i in range(NLEGS)])
        self.adr_belly = int(_sensor_adr(m, ["belly"])[0])
        self.adr_acc = int(_sensor_adr(m, ["imu_acc"])[0])
        self.adr_pos = int(_sensor_adr(m, ["torso_pos"])[0])
        self.adr_quat = int(_sensor_adr(m, ["torso_quat"])[0])
        wj = _ids(m, mujoco.mjtObj.mjOBJ_JOINT, [f"whisker{k}_{a}" for k in range(2) for a in ("pitch", "yaw")])
        self.qadr_whisker = m.jnt_qposadr[wj].reshape(2, 2)
        self.whisker_rest = np.zeros((2, 2))
        self.pyro_sites = _ids(m, mujoco.mjtObj.mjOBJ_SITE, [f"pyro{k}" for k in range(5)])
        self.heat = np.array([h[:3] for h in heat_sources], dtype=float).reshape(-1, 3)
        self.heat_strength = np.array([h[3] for h in heat_sources], dtype=float)
        self.torso = int(_ids(m, mujoco.mjtObj.mjOBJ_BODY, ["torso"])[0])
        self.incline_state = None
        self.ir_range = spec.ir_range
        self._d = None

    def _views(self, d):
        if d is not self._d:
            self._d = d
            self._force, self._sd, self._qpos = d.actuator_force, d.sensordata, d.qpos
        return self._force, self._sd, self._qpos

    def settle(self, d: mujoco.MjData) -> None:
        """Take the whiskers' present bend as their rest (gravity sags them a little)."""
        self.whisker_rest = d.qpos[self.qadr_whisker].copy()

    # Each reader returns the robot's value for one sensor, before noise.
    def _force_beta(self, d):
        return -1000.0 * self._views(d)[0][self.act_beta]

    def _force_alpha(self, d):
        return 1000.0 * self._views(d)[0][self.act_alpha]

    def _whisker(self, d):
        _f, sd, qpos = self._views(d)
        bend = np.hypot(*(qpos[self.qadr_whisker] - self.whisker_rest).T)
        return (bend > WHISKER_BEND) | (sd[self.adr_whisker] > WHISKER_FORCE)

    def _belly(self, d):
        return self._views(d)[1][self.adr_belly] > BELLY_FORCE

    def _ir(self, d):
        r = self._views(d)[1][self.adr_ir]
        hit = (r > 0) & (r <= self.ir_range)
        return np.where(hit, np.minimum(1023.0, 1023.0 * IR_NEAR / np.maximum(r, 1e-6)), 0.0)

    def _pyro(self, d):
        if not len(self.heat):
            return np.zeros(5)
        pos = d.site_xpos[self.pyro_sites]                      # 5 x 3
        axis = d.site_xmat[self.pyro_sites][:, [2, 5, 8]]        # site z axes, 5 x 3
        v = self.heat[None, :, :] - pos[:, None, :]              # 5 x H x 3
        dist = np.linalg.norm(v, axis=2)
        c = np.clip(np.einsum("khc,kc->kh", v, axis) / np.maximum(dist, 1e-6), 0.0, 1.0)
        heat = self.heat_strength[None, :] * c ** 2 / (1.0 + (dist / PYRO_D0) ** 2)
        return np.clip(1023.0 * heat.sum(axis=1), 0, 1023)

    def _incline(self, d):
        sd = self._views(d)[1]
        pitch = math.degrees(math.atan2(sd[self.adr_acc], sd[self.adr_acc + 2])) * 10.0
        if self.incline_state is None:
            self.incline_state = pitch
        k = self.tick_dt / (INCLINE_TAU + self.tick_dt)
        self.incline_state += k * (pitch - self.incline_state)
        return self.incline_state

    def read(self, d: mujoco.MjData, names) -> dict:
        """The named sensors' values, noisy, as numpy arrays or scalars of the robot's types."""
        nz, rng, out = self.noise, self.rng, {}
        for name in names:
            if name == "force_beta" or name == "force_alpha":
                v = self._force_beta(d) if name == "force_beta" else self._force_alpha(d)
                if nz.force:
                    v = v + rng.normal(0.0, nz.force, v.shape)
                out[name] = np.minimum(np.maximum(np.rint(v), -1023), 1023).astype(np.int16)
            elif name == "ir" or name == "pyro":
                v = self._ir(d) if name == "ir" else self._pyro(d)
                s = nz.ir if name == "ir" else nz.pyro
                if s:
                    v = np.where(v > 0, v + rng.normal(0.0, s, v.shape), v)
                out[name] = np.minimum(np.maximum(np.rint(v), 0), 1023).astype(np.uint16)
            elif name == "whisker" or name == "belly":
                v = self._whisker(d) if name == "whisker" else np.bool_(self._belly(d))
                if nz.switch_flip:
                    v = v ^ (rng.random(np.shape(v)) < nz.switch_flip)
                out[name] = np.asarray(v, dtype=np.bool_)
            elif name == "incline":
                v = self._incline(d)
                if nz.incline:
                    v += rng.normal(0.0, nz.incline)
                out[name] = np.int16(max(-900, min(900, round(v))))
            elif name in ("cmd_speed", "cmd_turn", "cmd_gait"):
                out[name] = self.commands[("cmd_speed", "cmd_turn", "cmd_gait").index(name)]
            else:
                raise ModelError(f"the simulated robot has no sensor `{name}`")
        return out

    def truth(self, d: mujoco.MjData) -> dict:
        """Ground truth for metrics: never an input of the controller."""
        return {
            "pos": d.sensordata[self.adr_pos:self.adr_pos + 3].copy(),
            "quat": d.sensordata[self.adr_quat:self.adr_quat + 4].copy(),
            "feet": d.sensordata[self.adr_feet] > FOOT_FORCE,
            "belly": bool(d.sensordata[self.adr_belly] > BELLY_FORCE),
        }
