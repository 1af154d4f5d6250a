"""The charge-control law (physics/charge_control.py) against MODEL.md's statements, checked
by finite differences of V = 1 - Ĥ·t̂ and of the angle along Ḣ = Q M_q, and the charging
against a numerical integration."""

import math

import numpy as np
import pytest
from lorentz_fmu.physics.charge_control import charge_after, control, fall_rate, saturate, unit_target
from scipy.integrate import solve_ivp

FD_STEP = 1e-3  # s, of the central differences (V is smooth: error ~ step² |V'''|)
FD_REL_TOL = 1e-6  # 1, of the largest rate


def V(H, t_hat):
    H = np.asarray(H)
    return 1.0 - H @ t_hat / np.linalg.norm(H)


def angle(H, t_hat):
    H_hat = np.asarray(H) / np.linalg.norm(H)
    return math.atan2(np.linalg.norm(np.cross(H_hat, t_hat)), H_hat @ t_hat)


def cases(n, seed):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        t_hat = unit_target(tuple(rng.normal(size=3)))
        H = rng.normal(scale=40.0, size=3)
        Mq = rng.normal(scale=1e-2, size=3)  # N.m/C: large, so that H turns measurably over the difference
        yield tuple(H), tuple(Mq), np.array(t_hat)


@pytest.mark.parametrize("width", [0.0, 0.01, 0.5])
def test_the_commanded_charge_never_increases_V(width):
    for H, Mq, t_hat in cases(200, 3):
        law = control(H, Mq, tuple(t_hat), 2.0, width)
        assert abs(law.Q_cmd) <= 2.0
        M = law.Q_cmd * np.asarray(Mq)  # Ḣ = M = Q M_q
        dV = (V(np.add(H, FD_STEP * M), t_hat) - V(np.subtract(H, FD_STEP * M), t_hat)) / (2 * FD_STEP)
        scale = 2.0 * np.linalg.norm(Mq) / np.linalg.norm(H)  # 1/s, the largest |dV/dt|
        assert dV <= FD_REL_TOL * scale
        if width == 0.0:
            assert abs(law.Q_cmd) == 2.0  # bang-bang (s = 0 has probability zero)


def test_the_bound_is_the_fastest_fall_of_the_angle_and_the_law_reaches_it_outside_the_band():
    for H, Mq, t_hat in cases(100, 5):
        law = control(H, Mq, tuple(t_hat), 1.5, 0.0)
        falls = []
        for Q in (-1.5, -0.4, 0.0, 0.9, 1.5):  # dθ/dt is linear in Q: the extremes are at ±Q_max
            M = Q * np.asarray(Mq)
            d = (angle(np.add(H, FD_STEP * M), t_hat) - angle(np.subtract(H, FD_STEP * M), t_hat)) / (
                2 * FD_STEP
            )
            assert -d == pytest.approx(
                fall_rate(Q, H, Mq, tuple(t_hat)), rel=FD_REL_TOL, abs=1e-12 * law.fall_rate_max
            )
            falls.append(-d)
        assert max(falls) == pytest.approx(law.fall_rate_max, rel=FD_REL_TOL)
        assert fall_rate(law.Q_cmd, H, Mq, tuple(t_hat)) == pytest.approx(law.fall_rate_max, rel=1e-12)


def test_the_angle_is_accurate_near_the_target():
    t_hat = (0.0, 0.0, 1.0)
    for small in (1e-3, 1e-9, 1e-15):
        H = (44.0 * math.sin(small), 0.0, 44.0 * math.cos(small))
        assert control(H, (1.0, 0.0, 0.0), t_hat, 1.0, 0.01).angle == pytest.approx(small, rel=1e-12)


def test_saturation():
    assert [saturate(x, 0.1) for x in (-1.0, -0.05, 0.0, 0.05, 1.0)] == [-1.0, -0.5, 0.0, 0.5, 1.0]
    assert [saturate(x, 0.0) for x in (-1e-300, 0.0, 1e-300)] == [-1.0, 0.0, 1.0]


@pytest.mark.parametrize("tau", [0.5, 10.0, 100.0])
def test_the_charging_step_is_the_first_order_system_integrated(tau):
    Q0, Q_cmd, h = -0.8, 0.6, 37.0
    sol = solve_ivp(lambda t, q: (Q_cmd - q) / tau, (0.0, h), [Q0], method="DOP853", rtol=1e-13, atol=1e-15)
    assert charge_after(Q0, Q_cmd, tau, h) == pytest.approx(sol.y[0, -1], abs=1e-12)  # C
    assert charge_after(Q0, Q_cmd, 0.0, h) == Q_cmd


def test_a_zero_target_is_refused_naming_it():
    with pytest.raises(
        ValueError, match=r"\(target_X, target_Y, target_Z\) = \(0.0, 0.0, 0.0\) have norm 0.0"
    ):
        unit_target((0.0, 0.0, 0.0))
    assert unit_target((0.0, 3.0, 4.0)) == (0.0, 0.6, 0.8)
