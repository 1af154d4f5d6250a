"""examples/real_sky.py, run small (two minutes of the day it shows) with the plot written:
each run's field against the physics layer at the positions the unit reported, the epoch's
dipole within its bounds, J2's node against its secular rate, and the drift it measures."""

import importlib
import math
import sys
from pathlib import Path

import numpy as np
import pytest
from lorentz_fmu.physics import igrf, reference
from lorentz_fmu.physics.orbit import Elements
from lorentz_fmu.physics.orbit_j2 import j2_rates, mean_elements

ROOT = Path(__file__).resolve().parents[2]
FIELD_TOL = 1e-6 * igrf.NANOTESLA  # T: the unit calls the same IGRF code, only plumbing may differ
STOP = 120.0  # s


@pytest.fixture(scope="module")
def real_sky():
    sys.path.insert(0, str(ROOT / "examples"))
    try:
        return importlib.import_module("real_sky")
    finally:
        sys.path.remove(str(ROOT / "examples"))


@pytest.fixture(scope="module")
def runs(real_sky, fmu_dir):
    return real_sky.run_sky(stop=STOP, build_dir=fmu_dir)


def positions(res):
    return np.column_stack([res[f"torque.{c}"] for c in "XYZ"])


def test_igrf_runs_see_igrf_at_their_positions(real_sky, runs):
    jd0 = real_sky.jd_from_iso(real_sky.EPOCH)
    for name in ("IGRF-14 degree 13", "IGRF-14 degree 13, J2"):
        res = runs[name]
        assert len(res) == int(STOP / 0.5) + 1
        for k in range(0, len(res), 40):
            B = math.hypot(*igrf.field_N(tuple(positions(res)[k]), jd0, float(res["time"][k]), 13))
            assert abs(res["torque.B"][k] - B) < FIELD_TOL, (name, k)


def test_epoch_dipole_lies_between_its_equator_and_pole_values(real_sky, runs):
    B0 = igrf.dipole_parameters(real_sky.jd_from_iso(real_sky.EPOCH))[0]  # T.m3
    res = runs["IGRF-14 centred dipole"]
    scale = B0 / np.linalg.norm(positions(res), axis=1) ** 3
    assert np.all((res["torque.B"] >= scale * (1 - 1e-12)) & (res["torque.B"] <= 2 * scale * (1 + 1e-12)))
    # and it is not the report's dipole (7.943e15 T.m3, 11.5 deg, eta_m0 = 0): here 2-3 uT apart
    assert np.abs(res["torque.B"] - runs["report dipole"]["torque.B"]).min() > 1e-6


def test_j2_moves_the_node_at_its_secular_rate(real_sky, runs):
    table = real_sky.summary(runs)
    el = Elements(
        reference.A,
        reference.E,
        reference.INC,
        reference.RAAN,
        reference.ARGP,
        reference.F0,
        reference.MU_EARTH,
    )
    m = mean_elements(el)
    expected = math.degrees(j2_rates(m.a, m.e, m.inc, m.mu).raan_dot * STOP)
    assert table["IGRF-14 degree 13, J2"]["node_change_deg"] == pytest.approx(expected, rel=1e-9)
    assert abs(table["IGRF-14 degree 13"]["node_change_deg"]) < 1e-12  # Kepler: a fixed node


def test_drift_grows_and_depends_on_the_field(real_sky, runs, tmp_path):
    table = real_sky.summary(runs)
    drifts = {n: row["drift_deg"] for n, row in table.items()}
    assert all(0 < d < 1 for d in drifts.values()), drifts  # deg in two minutes at Q = 1 C
    # the field model changes the drift by percent (|B| differs by 10 %)
    assert abs(drifts["IGRF-14 degree 13"] / drifts["report dipole"] - 1) > 0.01
    for res in runs.values():
        assert np.all(np.diff(res["drift_deg"][::20]) > 0)  # a steady drift, not noise
    real_sky.plot_sky(runs, str(tmp_path / "sky.png"))
    assert (tmp_path / "sky.png").stat().st_size > 10_000
