"""examples/torque_budget.py run small (docs/torque_budget.md runs it whole): each torque of
the orbit budget within its closed-form bound, the equal-charge formula against a run at that
charge, and the secular runs against Euler's law dH_N/dt = M_N and the torque-free floor."""

import importlib
import sys
from pathlib import Path

import numpy as np
import pytest
from lorentz_fmu.physics.reference import ENVIRONMENT

ROOT = Path(__file__).resolve().parents[2]
STOP, STEP = 20.0, 0.5  # s: the orbit budget, short
ROUND_OFF = 1e-12  # 1, relative: a bound that must hold up to the arithmetic of |.|


@pytest.fixture(scope="module")
def tb():
    sys.path.insert(0, str(ROOT / "examples"))
    try:
        return importlib.import_module("torque_budget")
    finally:
        sys.path.remove(str(ROOT / "examples"))


@pytest.fixture(scope="module")
def budget(tb, fmu_dir):
    return tb.orbit_budget(stop=STOP, step=STEP, build_dir=fmu_dir)


def test_each_torque_lies_within_its_closed_form_bound(tb, budget):
    p = ENVIRONMENT
    m = budget["magnitude"]
    assert len(budget["time"]) == round(STOP / STEP) + 1
    assert set(m) == set(tb.NAMES.values()) | set(tb.LORENTZ.values())
    # gravity gradient: |r x I r| 3 mu / r^5 <= 3 mu (I_max - I_min) / (2 r^3), r >= a (1 - e)
    r_min = p.a * (1.0 - p.e)
    gg_bound = 3.0 * p.mu * (p.Iz - p.Ix) / (2.0 * r_min**3)
    assert 0.0 < m["gravity gradient"].max() <= gg_bound * (1 + ROUND_OFF)
    # residual dipole: |m x B| <= |m| |B|, with |B| from the torque unit (the same sky)
    m_res = np.linalg.norm([p.m_res_x, p.m_res_y, p.m_res_z])
    assert (m["residual dipole"] <= m_res * budget["B"] * (1 + ROUND_OFF)).all()
    assert m["residual dipole"].max() > 0.0
    # eddy currents: |k (W x B) x B| = k |B|^2 |W_perp| <= k |B|^2 |W|
    assert (m["eddy currents"] <= p.k_eddy * budget["B"] ** 2 * budget["w"] * (1 + ROUND_OFF)).all()
    assert m["eddy currents"].max() > 0.0
    # the realistic charge: the electric torque is five orders below the others (issue 13)
    for name in tb.LORENTZ.values():
        assert 0.0 < budget["peak"][name] < 1e-4 * budget["mean"]["residual dipole"]
    for name, series in m.items():
        assert budget["peak"][name] == series.max() and budget["mean"][name] == pytest.approx(series.mean())


def test_at_the_equal_charge_the_electric_torque_equals_the_other(tb, budget, fmu_dir):
    charges = tb.equal_charges(budget)
    name, other = tb.LORENTZ[1], "gravity gradient"
    q = charges[name][other]
    assert 1e-3 < q < 10.0  # the estimate: from about 0.1 C up
    again = tb.orbit_budget(stop=STOP, step=STEP, build_dir=fmu_dir, charge=q)
    # the body turns a little differently at that charge; over 20 s the means move by far less
    assert again["mean"][name] == pytest.approx(budget["mean"][other], rel=1e-3)


@pytest.fixture(scope="module")
def secular(tb, fmu_dir):
    return tb.secular_effects(stop=60.0, step=5.0, build_dir=fmu_dir, torques=("eddy currents", "none"))


def test_the_secular_runs_obey_eulers_law_and_the_free_floor(secular):
    eddy, free = secular["eddy currents"], secular["none"]
    # dH_N/dt = M_N: the angular momentum's change is the impulse the environment unit delivered
    # through the second port (the predictor-corrector's ramps: the trapezoid rule). Measured
    # 9e-10 of the impulse; a port that held its input over the step would be 5e-3 off.
    assert np.linalg.norm(eddy["impulse"]) > 0.0
    assert np.linalg.norm(eddy["dH"] - eddy["impulse"]) <= 1e-6 * np.linalg.norm(eddy["impulse"])
    # eddy currents only dissipate: the spin slows
    assert eddy["final_spin_rate_change"] < 0.0
    assert eddy["final_drift_deg"] > 1e3 * max(free["final_drift_deg"], 1e-15)
    # torque-free, H is conserved up to the integrator's tolerance (rtol = 1e-12)
    assert free["final_drift_deg"] < 1e-8 and abs(free["final_spin_rate_change"]) < 1e-10
