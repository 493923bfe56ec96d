"""Gaits written in Python over the robot's units, for physics tests beside the BL programs."""
from __future__ import annotations

import numpy as np

TRIPOD = (np.array([0, 2, 4]), np.array([1, 3, 5]))


def stand(t, readings):
    return np.zeros(6), np.zeros(6)


def tripod(period=1.0, swing=200, lift=600):
    """Open-loop tripod in 0.1 degree units: {0,2,4} and {1,3,5} alternate, half a period each."""
    group = np.zeros(6)
    group[list(TRIPOD[1])] = 0.5

    def fn(t, readings):
        p = (t / period + group) % 1.0
        up = p < 0.5
        a = np.where(up, swing * (-1 + 4 * p), swing * (1 - 4 * (p - 0.5)))
        b = np.where(up, lift * np.sin(np.pi * p / 0.5), 0.0)
        return np.rint(a), np.rint(b)
    return fn
