"""The derived spin-axis outputs (lorentz_fmu.derived) against closed forms built forward
(from spherical angles to vectors), independent of the atan2 inversions under test."""

import math

import numpy as np
import pytest
from lorentz_fmu.derived import derived_columns, spin_axis, with_derived

ANGLE_TOL_DEG = 1e-9  # round-off of a few operations on angles of order 100 deg


def _result(t, H, T=None) -> np.ndarray:
    """A result with H in N [N.m.s] and the kinetic energy T [J] (0 if None)."""
    cols = ["time"] + [f"attitude.{v}" for v in ("HX", "HY", "HZ", "T_rot")] + ["torque.B"]
    out = np.zeros(len(t), dtype=[(c, np.float64) for c in cols])
    out["time"] = t
    for i, v in enumerate(("HX", "HY", "HZ")):
        out[f"attitude.{v}"] = H[:, i]
    out["attitude.T_rot"] = 0.0 if T is None else T
    out["torque.B"] = 3e-5
    return out


def _unit(ra_deg, dec_deg) -> np.ndarray:
    ra, dec = np.broadcast_arrays(np.radians(ra_deg), np.radians(dec_deg))
    return np.column_stack([np.cos(dec) * np.cos(ra), np.cos(dec) * np.sin(ra), np.sin(dec)])


def test_torque_free_axisymmetric_spinner():
    # Torque-free axisymmetric body I = diag(It, It, Ia): H fixed in N; the body rates cone
    # around the symmetry axis at the body nutation rate lam. The rate about the spin axis is
    # W . H_B / |H_B|, formed here in the body frame from W and I (the code uses 2T/|H|).
    t = np.linspace(0.0, 600.0, 601)
    It, Ia = 8.5, 12.4  # kg.m2
    w_perp, wz, lam = 0.01, 0.5, 0.3
    W = np.column_stack([w_perp * np.cos(lam * t), w_perp * np.sin(lam * t), np.full_like(t, wz)])
    H_B = W * np.array([It, It, Ia])
    H_norm = np.linalg.norm(H_B, axis=1)
    T = 0.5 * np.sum(W * H_B, axis=1)
    H = H_norm[:, None] * np.repeat(_unit(123.0, -31.0), len(t), axis=0)
    d = spin_axis(_result(t, H, T))
    assert np.max(np.abs(d["spin_ra"] - 123.0)) < ANGLE_TOL_DEG
    assert np.max(np.abs(d["spin_dec"] + 31.0)) < ANGLE_TOL_DEG
    assert np.max(np.abs(d["spin_drift"])) < ANGLE_TOL_DEG
    want = np.sum(W * H_B, axis=1) / H_norm
    assert np.max(np.abs(d["spin_rate"] - want)) < 4e-16 * wz * 4  # rad/s, a few ulps
    # and it differs from |W| (which nutation would modulate if the body were asymmetric)
    assert abs(d["spin_rate"][0] - np.linalg.norm(W[0])) > 1e-6


def test_precessing_axis_at_a_known_rate():
    # H precesses about Z on a cone of half-angle alpha at rate omega: RA = omega t,
    # Dec = 90 - alpha, and the angle from H(0) is the chord's, 2 asin(sin(alpha) sin(omega t / 2)).
    alpha, omega = math.radians(40.0), 2 * math.pi / 5400.0  # one turn per 90 min
    t = np.linspace(0.0, 5000.0, 1001)
    ra_true = np.degrees(omega * t)
    H = 3.0 * _unit(ra_true, 90.0 - math.degrees(alpha))
    d = spin_axis(_result(t, H))
    assert np.max(np.abs(d["spin_ra"] - ra_true % 360.0)) < ANGLE_TOL_DEG
    assert np.all((d["spin_ra"] >= 0.0) & (d["spin_ra"] < 360.0))
    assert np.max(np.abs(d["spin_dec"] - 50.0)) < ANGLE_TOL_DEG
    drift_true = np.degrees(2 * np.arcsin(np.sin(alpha) * np.sin(omega * t / 2)))
    assert np.max(np.abs(d["spin_drift"] - drift_true)) < ANGLE_TOL_DEG
    assert np.all(d["spin_rate"] == 0.0)


def test_wrap_of_right_ascension_across_zero():
    ra_true = np.array([358.0, 359.5, 0.5, 2.0])
    H = _unit(ra_true, 10.0)
    d = spin_axis(_result(np.arange(4.0), H))
    assert np.max(np.abs(d["spin_ra"] - ra_true)) < ANGLE_TOL_DEG


@pytest.mark.parametrize("angle_rad", [1e-12, 1e-9, 1e-6])
def test_drift_resolves_tiny_angles(angle_rad):
    # arccos(H0 . H) cannot see below ~1e-8 rad; the drift must, to a relative 1e-6.
    H = np.array([[0.0, 0.0, 10.0], [10.0 * math.sin(angle_rad), 0.0, 10.0 * math.cos(angle_rad)]])
    d = spin_axis(_result(np.arange(2.0), H))
    assert d["spin_drift"][0] == 0.0
    assert abs(math.radians(d["spin_drift"][1]) - angle_rad) < 1e-6 * angle_rad


def test_zero_momentum_is_nan_not_an_error():
    H = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    d = spin_axis(_result(np.arange(2.0), H))
    assert np.isnan(d["spin_ra"][0]) and np.isnan(d["spin_dec"][0]) and np.isnan(d["spin_drift"]).all()


def test_with_derived_appends_the_columns_and_keeps_the_rest():
    t = np.linspace(0.0, 10.0, 11)
    H = _unit(10.0 * t, 5.0)
    res = _result(t, H, 1.5 * t)
    out = with_derived(res)
    assert list(out.dtype.names) == list(res.dtype.names) + derived_columns()
    for name in res.dtype.names:
        assert np.array_equal(out[name], res[name])
    assert np.allclose(out["attitude.spin_rate"], 3 * t, rtol=1e-15, atol=0.0)  # 2 T / |H|, |H| = 1
    again = with_derived(out)  # idempotent: no duplicate columns
    assert again.dtype.names == out.dtype.names
    assert np.array_equal(again["attitude.spin_ra"], out["attitude.spin_ra"])


def test_missing_columns_named():
    res = np.zeros(3, dtype=[("time", float), ("attitude.HX", float)])
    with pytest.raises(KeyError, match=r"attitude\.HY.*attitude\.T_rot"):
        spin_axis(res)


def test_other_instance_name():
    t = np.arange(3.0)
    H = _unit(np.array([1.0, 2.0, 3.0]), 0.0)
    res = _result(t, H)
    res.dtype.names = [n.replace("attitude.", "sc.") for n in res.dtype.names]
    out = with_derived(res, attitude="sc")
    assert np.max(np.abs(out["sc.spin_ra"] - [1.0, 2.0, 3.0])) < ANGLE_TOL_DEG


def test_the_figures_bands_hold_a_fast_oscillations_envelope():
    from lorentz_fmu.plot import _bins, envelope

    # a 0.57 Hz spin-like oscillation under a one-orbit modulation, 10 samples a second
    t = np.arange(0.0, 5989.0, 0.1)
    amplitude = 2.0 + np.sin(2 * np.pi * t / 5989.0)
    y = amplitude * np.sin(3.56 * t)
    starts = _bins(len(t))
    assert 250 <= len(starts) <= 300 and starts[0] == 0
    tm, mean, lo, hi = envelope(t, y, starts)
    # within a 20 s bin the amplitude moves by at most 2 pi 20 / 5989 = 0.021
    a = 2.0 + np.sin(2 * np.pi * tm / 5989.0)
    assert np.max(np.abs(hi - a)) < 0.03 and np.max(np.abs(lo + a)) < 0.03
    assert np.max(np.abs(mean)) < 0.1  # about 35 periods a bin average out
    assert _bins(100) is None  # few rows: drawn as lines


def test_one_instance_that_is_both_units_gives_each_column_once():
    from lorentz_fmu.plot import plot_columns

    assert len(plot_columns("sc", "sc")) == len(set(plot_columns("sc", "sc"))) == 13
    assert len(plot_columns()) == 13  # 7 of the torque unit, H, T_rot, wx, wy


@pytest.mark.slow  # matplotlib's import and rendering: seconds
def test_the_figure_is_written_for_a_charged_spacecraft_result(tmp_path):
    pytest.importorskip("matplotlib")
    from lorentz_fmu.plot import plot_columns, plot_coupled

    t = np.linspace(0.0, 86400.0, 2000)
    cols = plot_columns("sc", "sc")
    res = np.zeros(len(t), dtype=[("time", float)] + [(c, float) for c in cols])
    res["time"] = t
    H = 100.0 * _unit(30.0 + 1e-4 * t, 60.0)
    for i, v in enumerate(("HX", "HY", "HZ")):
        res[f"sc.{v}"] = H[:, i]
    res["sc.T_rot"], res["sc.B"], res["sc.MX"] = 0.5 * 100.0 * 3.56, 3e-5, 1e-9 * np.sin(t)  # |H| wz / 2
    path = plot_coupled(res, tmp_path / "f.png", "sc", "sc", title="synthetic")
    assert path.stat().st_size > 30_000
