"""How far a co-simulation is from the monolithic reference (MODEL.md's measure)."""

from __future__ import annotations

import numpy as np

from ..physics.attitude import STATE_NAMES


def torque_effect_error(cosim: np.ndarray, reference: np.ndarray, torque_free: np.ndarray) -> float:
    """1: error of the torque's effect on a state vector (q1..q4, wx, wy, wz) at one time.

    The torque's effect is the state minus the torque-free state; its error is the largest
    component of (cosim - free) - (reference - free) = cosim - reference, relative to the
    largest component of the reference effect (reference - free).
    """
    cosim, reference, torque_free = (np.asarray(x, float) for x in (cosim, reference, torque_free))
    effect = np.abs(reference - torque_free).max()
    if effect == 0.0:
        raise ValueError("the reference shows no torque effect (is Q = 0?)")
    return float(np.abs(cosim - reference).max() / effect)


def state_row(result: np.ndarray, prefix: str = "attitude.", row: int = -1) -> np.ndarray:
    """The attitude state (q1..q4, wx, wy, wz) of one row of a result array."""
    return np.array([result[prefix + n][row] for n in STATE_NAMES])
