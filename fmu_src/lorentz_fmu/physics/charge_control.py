"""Charge-modulation attitude control: a saturated Lyapunov law that turns the angular
momentum H (in N) toward a unit target t̂ by choosing the satellite's charge Q.

Both torque models are linear in the charge, M = Q M_q (MODEL.md, "Charge control"). With
V = 1 - Ĥ·t̂ and Ḣ = M:

    dV/dt = -t̂ᵀ(I - ĤĤᵀ) M / |H| = -Q (e'·M_q) / |H|,    e' = (I - ĤĤᵀ) t̂,

so any Q with the sign of s = e'·M̂_q makes V fall. The law commands

    Q_cmd = Q_max sat(s / width)    (width > 0; sat clamps to [-1, 1])
    Q_cmd = Q_max sign(s)           (width = 0: bang-bang, sign(0) = 0)

and a first-order charging system follows it, dQ/dt = (Q_cmd - Q) / tau, advanced exactly
over a step with Q_cmd held: Q(t + h) = Q_cmd + (Q(t) - Q_cmd) exp(-h / tau); tau = 0 makes
Q = Q_cmd. Derivation and its limits: docs/charge_control.md.

Standard library only (runs inside the ChargeController FMU).
"""

from __future__ import annotations

import math
from typing import NamedTuple

from .vec import Vec3, cross, dot, norm


class ControlOutputs(NamedTuple):
    """What the law gives for one H and one M_q (units per field)."""

    Q_cmd: float  # C, the commanded charge, within +-Q_max
    angle: float  # rad, between H and the target
    s: float  # 1, e'·M̂_q: the switching function (|s| <= sin angle)
    fall_rate_max: float  # rad/s, Q_max |e·M_q| / |H|: the fastest the angle can fall now


def unit_target(target_N: Vec3) -> Vec3:
    """1: the target direction normalized; ValueError naming target_X, target_Y, target_Z if
    it is zero or not finite."""
    n = norm(target_N)
    if not (math.isfinite(n) and n > 0.0):
        raise ValueError(
            f"parameters (target_X, target_Y, target_Z) = {tuple(target_N)} have norm {n!r} "
            "(valid: finite and non-zero; the target is normalized)"
        )
    return (target_N[0] / n, target_N[1] / n, target_N[2] / n)


def saturate(x: float, width: float) -> float:
    """1: sat(x / width) in [-1, 1] for width > 0; sign(x) for width = 0 (0 at x = 0)."""
    if width > 0.0:
        y = x / width
        return 1.0 if y > 1.0 else -1.0 if y < -1.0 else y
    return 1.0 if x > 0.0 else -1.0 if x < 0.0 else 0.0


def control(H_N: Vec3, Mq_N: Vec3, t_hat: Vec3, Q_max: float, width: float) -> ControlOutputs:
    """The law's outputs for angular momentum H_N [N.m.s] (non-zero), torque per coulomb
    Mq_N [N.m/C], unit target t_hat, Q_max [C] > 0 and the saturation width [1] >= 0."""
    h = norm(H_N)
    H_hat = (H_N[0] / h, H_N[1] / h, H_N[2] / h)
    c = dot(H_hat, t_hat)
    # atan2 of |Ĥ × t̂| and Ĥ·t̂: accurate near 0 and pi, where acos is not
    angle = math.atan2(norm(cross(H_hat, t_hat)), c)
    e_perp = (t_hat[0] - c * H_hat[0], t_hat[1] - c * H_hat[1], t_hat[2] - c * H_hat[2])
    sigma = dot(e_perp, Mq_N)  # N.m/C: e'·M_q
    mq = norm(Mq_N)
    s = sigma / mq if mq > 0.0 else 0.0
    e_len = norm(e_perp)
    # dθ/dt = -Q (e·M_q)/|H| with e = e'/|e'| (dV/dt divided by sin θ = |e'|)
    bound = Q_max * abs(sigma) / (e_len * h) if e_len > 0.0 else 0.0
    return ControlOutputs(Q_max * saturate(s, width), angle, s, bound)


def charge_after(Q: float, Q_cmd: float, tau: float, step: float) -> float:
    """C: the charge after ``step`` [s] of dQ/dt = (Q_cmd - Q)/tau from Q [C], Q_cmd held;
    tau [s] = 0 is instantaneous. Stays between Q and Q_cmd, so within +-Q_max if both are."""
    if tau == 0.0:
        return Q_cmd
    return Q_cmd + (Q - Q_cmd) * math.exp(-step / tau)


def fall_rate(Q: float, H_N: Vec3, Mq_N: Vec3, t_hat: Vec3) -> float:
    """rad/s: the rate at which the angle between H_N and t_hat falls under the charge Q [C],
    Q (e·M_q) / |H| (0 where H is along ±t̂ and e is undefined)."""
    h = norm(H_N)
    H_hat = (H_N[0] / h, H_N[1] / h, H_N[2] / h)
    c = dot(H_hat, t_hat)
    e_perp = (t_hat[0] - c * H_hat[0], t_hat[1] - c * H_hat[1], t_hat[2] - c * H_hat[2])
    e_len = norm(e_perp)
    return Q * dot(e_perp, Mq_N) / (e_len * h) if e_len > 0.0 else 0.0
