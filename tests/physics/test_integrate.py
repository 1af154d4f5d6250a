"""The DOP853 integrator against closed forms: its order (a wrong coefficient drops it) and
its error control."""

import math

import pytest
from lorentz_fmu.physics.integrate import advance


def oscillator(t, y):
    return [y[1], -y[0]]


def fixed_step_error(h: float) -> float:
    # rtol so loose that every step is accepted: the step is max_step, fixed.
    res = advance(oscillator, 0.0, [1.0, 0.0], 10.0, h, 1.0, 1.0, h)
    assert res.ok and res.rejected == 0
    return math.hypot(res.y[0] - math.cos(10.0), res.y[1] + math.sin(10.0))


def test_order_eight_on_the_harmonic_oscillator():
    e1, e2 = fixed_step_error(0.5), fixed_step_error(0.25)
    order = math.log2(e1 / e2)
    assert 7.5 < order < 9.0, order  # Dormand & Prince 1980: order 8


@pytest.mark.parametrize("tol", [1e-6, 1e-9, 1e-12])
def test_error_follows_the_tolerance(tol):
    res = advance(oscillator, 0.0, [1.0, 0.0], 20.0, 0.0, tol, tol, 10.0)
    err = math.hypot(res.y[0] - math.cos(20.0), res.y[1] + math.sin(20.0))
    assert res.ok and err < 100 * tol


def test_lands_on_t_end_and_carries_the_step_size():
    res1 = advance(oscillator, 0.0, [1.0, 0.0], 0.3, 0.0, 1e-10, 1e-10, 10.0)
    assert res1.t == 0.3
    res2 = advance(oscillator, 0.3, res1.y, 0.6, res1.h, 1e-10, 1e-10, 10.0)
    assert res2.t == 0.6 and res2.h >= res1.h * 0.999  # a clipped last step does not shrink it
