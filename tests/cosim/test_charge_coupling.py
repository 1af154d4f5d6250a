"""The controller's charge through every coupling scheme and algorithm (issue 14): Q_in is an
exchanged input like any other (it has no rate input, so it is held over a step), the torque
the attitude receives is the controller's charge times the torque per coulomb, and the
schemes agree on what the charge does."""

from pathlib import Path

import numpy as np
import pytest
from lorentz_fmu.api import open_scenario, prepare_scenario, simulate_scenario
from lorentz_fmu.scenario import validate

SCENARIO = Path(__file__).resolve().parents[2] / "examples" / "charge_control.toml"
STOP = 30.0  # s
LINEAR_REL_TOL = 1e-14  # 1: M(Q) against Q M(1 C), a few roundings
# 1, the fall of the angle over the run, the hold against the predictor-corrector at 0.2 s
# (measured: 1e-4 Gauss-Seidel; 0.7% Jacobi, whose torque takes the charge a step late)
SCHEME_REL_TOL = 0.02


@pytest.fixture(scope="module")
def runs(fmu_dir):
    out = {}
    for scheme, algorithm in (
        ("predictor-corrector", "gauss-seidel"),
        ("hold", "gauss-seidel"),
        ("hold", "jacobi"),
    ):
        sc = open_scenario(SCENARIO, build_dir=fmu_dir)
        sc.stop, sc.scheme, sc.algorithm = STOP, scheme, algorithm
        sc.outputs += ["torque.MqX", "torque.MqY", "torque.MqZ"]
        prepare_scenario(sc, build_dir=fmu_dir)
        validate(sc)
        out[scheme, algorithm] = simulate_scenario(sc)
    return out


def test_the_torque_is_the_controllers_charge_in_every_scheme(runs):
    for key, res in runs.items():
        M = np.column_stack([res[f"torque.M{c}"] for c in "XYZ"])
        Mq = np.column_stack([res[f"torque.Mq{c}"] for c in "XYZ"])
        Q = res["controller.Q"]
        assert np.all(np.abs(Q) <= 1.0), key
        err = np.max(np.abs(M - Q[:, None] * Mq)) / np.max(np.abs(M))
        assert err <= LINEAR_REL_TOL, key


def test_the_schemes_agree_on_the_fall_of_the_angle(runs):
    falls = {k: r["controller.angle"][0] - r["controller.angle"][-1] for k, r in runs.items()}
    ref = falls["predictor-corrector", "gauss-seidel"]
    assert ref > 0
    for key, fall in falls.items():
        assert fall == pytest.approx(ref, rel=SCHEME_REL_TOL), key
