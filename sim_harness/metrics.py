"""Metrics of one episode from its ground-truth trace."""
from __future__ import annotations

import math

import numpy as np

BODY_LENGTH_CM = 35.0
FALL_TILT_DEG = 45.0       # a body tilted further than this has fallen
STUCK_WINDOW_S = 1.0
STUCK_SPEED_CMS = 0.5      # slower than this over a whole window is stuck
SWING_GAP = 0.002          # m: a foot this far above the terrain under it is in swing


def yaw_of(q: np.ndarray) -> np.ndarray:
    w, x, y, z = q.T
    return np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))


def up_z(q: np.ndarray) -> np.ndarray:
    """World z of the body's z axis: 1 level, 0 on its side, negative upside down."""
    w, x, y, z = q.T
    return 1 - 2 * (x * x + y * y)


def _onsets(flag: np.ndarray) -> int:
    f = np.asarray(flag, bool)
    return int(f[0]) + int(np.count_nonzero(f[1:] & ~f[:-1])) if len(f) else 0


def in_swing(tr) -> np.ndarray:
    """Ticks x 6: the foot is in swing (the leg is stepping), by geometry: more than SWING_GAP above
    the terrain under it. A foot resting on the ground without load (its touch sensor quiet, the
    weight on the others) is in stance, as on the paper's Fig. 6; a trace without foot heights falls
    back on the touch sensors."""
    gap = getattr(tr, "foot_gap", None)
    if gap is None:
        return ~tr.feet
    return gap > SWING_GAP


def compute(tr) -> dict:
    n = len(tr.t)
    if n == 0:
        return {}
    dt = 1.0 / tr.tick_hz
    T = n * dt
    p0 = tr.pos[0]
    yaw = np.unwrap(yaw_of(tr.quat))
    h0 = yaw[0]
    fwd = np.array([math.cos(h0), math.sin(h0)])
    disp = tr.pos[-1, :2] - p0[:2]
    forward_cm = float(disp @ fwd) * 100
    lateral_cm = float(disp @ np.array([-fwd[1], fwd[0]])) * 100
    k = max(1, int(round(0.1 / dt)))        # path length on 0.1 s samples, so sway does not count
    pts = tr.pos[::k, :2]
    path_cm = float(np.linalg.norm(np.diff(pts, axis=0), axis=1).sum()) * 100
    tilt = np.degrees(np.arccos(np.clip(up_z(tr.quat), -1, 1)))
    w = max(1, int(round(STUCK_WINDOW_S / dt)))
    stuck = 0.0
    for s in range(0, n - w + 1, w):
        if np.linalg.norm(tr.pos[s + w - 1, :2] - tr.pos[s, :2]) * 100 < STUCK_SPEED_CMS * STUCK_WINDOW_S:
            stuck += STUCK_WINDOW_S
    swing = in_swing(tr).sum(axis=1)
    unloaded = (~tr.feet).sum(axis=1)
    return {
        "duration_s": round(T, 4),
        "forward_speed_cm_s": round(forward_cm / T, 3),
        "forward_speed_bl_s": round(forward_cm / T / BODY_LENGTH_CM, 4),
        "distance_forward_cm": round(forward_cm, 2),
        "distance_lateral_cm": round(lateral_cm, 2),
        "path_length_cm": round(path_cm, 2),
        "heading_deg": round(math.degrees(yaw[-1] - h0), 2),
        "turn_rate_deg_s": round(math.degrees(yaw[-1] - h0) / T, 3),
        "mean_legs_in_swing": round(float(swing.mean()), 3),
        "mean_legs_in_contact": round(float(6 - swing.mean()), 3),
        "mean_legs_unloaded": round(float(unloaded.mean()), 3),
        "body_height_cm": round(float(np.mean(tr.pos[:, 2])) * 100, 2),
        "max_tilt_deg": round(float(tilt.max()), 2),
        "falls": _onsets(tilt > FALL_TILT_DEG),
        "flips": _onsets(up_z(tr.quat) < 0),
        "belly_contacts": _onsets(tr.belly),
        "belly_contact_time_s": round(float(tr.belly.sum() * dt), 3),
        "time_stuck_s": stuck,
        "wall_s": round(tr.wall_s, 3),
        "realtime_factor": round(T / tr.wall_s, 1) if tr.wall_s > 0 else None,
    }


LABELS = [
    ("forward_speed_cm_s", "forward speed", "cm/s"),
    ("forward_speed_bl_s", "forward speed", "body lengths/s"),
    ("distance_forward_cm", "distance forward", "cm"),
    ("distance_lateral_cm", "drift sideways", "cm"),
    ("path_length_cm", "path length", "cm"),
    ("heading_deg", "heading change", "deg"),
    ("turn_rate_deg_s", "turn rate", "deg/s"),
    ("mean_legs_in_swing", "legs in swing (mean)", "legs"),
    ("mean_legs_unloaded", "feet without load (mean)", "legs"),
    ("body_height_cm", "body height (mean)", "cm"),
    ("max_tilt_deg", "max tilt", "deg"),
    ("falls", "falls", ""),
    ("flips", "flips", ""),
    ("belly_contacts", "belly contacts", ""),
    ("time_stuck_s", "time stuck", "s"),
    ("duration_s", "simulated", "s"),
    ("realtime_factor", "speed", "x real time"),
]


def table(m: dict) -> str:
    rows = [(label, m[k], unit) for k, label, unit in LABELS if k in m]
    wl = max(len(r[0]) for r in rows)
    return "\n".join(f"  {label:<{wl}}  {v!s:>9}  {unit}" for label, v, unit in rows)


def mean(ms: list) -> dict:
    """The mean of each numeric metric over episodes."""
    keys = [k for k in ms[0] if isinstance(ms[0][k], (int, float)) and ms[0][k] is not None]
    return {k: round(float(np.mean([m[k] for m in ms])), 4) for k in keys}
