"""The native units against the pythonfmu ones (the reference implementation): every
output, for seeded random parameter sets over the valid ranges, both torque models and
random inputs. The two run the same operations in the same order on IEEE doubles, so
they may differ only where libm and CPython's math module round differently."""

import math
import sys

import numpy as np
import pytest
from lorentz_fmu.cosim.instance import OK, FmuInstance
from lorentz_fmu.fmi import lorentz_torque as lt
from lorentz_fmu.fmi import rigid_body_attitude as rba

AGREEMENT_REL_TOL = 1e-12  # 1, of each output's largest magnitude over the run
TORQUE_OUTPUTS = [v.name for v in lt.VARIABLES if v.causality == "output"]
ATTITUDE_OUTPUTS = [v.name for v in rba.VARIABLES if v.causality == "output"]


def random_torque_parameters(rng: np.random.Generator, model: int) -> dict[str, float]:
    a = rng.uniform(6.6e6, 4.2e7)  # m, LEO to GEO
    e = rng.uniform(0.0, min(0.9, 1.0 - 6378137.0 / a))  # perigee above the Earth's radius
    return {
        "a": a,
        "e": e,
        "inc": rng.uniform(0.0, math.pi),
        "raan": rng.uniform(-10.0, 10.0),
        "argp": rng.uniform(-10.0, 10.0),
        "f0": rng.uniform(-20.0, 20.0),
        "Q": rng.choice([-1.0, 1.0]) * 10 ** rng.uniform(-7, 0),
        "d": rng.uniform(0.0, 3.0),
        "h": rng.uniform(0.0, 3.0),
        "beta_m": rng.uniform(0.0, math.pi),
        "eta_m0": rng.uniform(-5.0, 5.0),
        "B0": 10 ** rng.uniform(15, 16.5),
        "omega_earth": rng.uniform(0.0, 2e-4),
        "torque_model": model,
        "cx": rng.uniform(-0.5, 0.5) if model == 2 else 0.0,
        "cy": rng.uniform(-0.5, 0.5) if model == 2 else 0.0,
        "cz": rng.uniform(-0.5, 0.5) if model == 2 else 0.0,
    }


def random_torque_inputs(rng: np.random.Generator) -> dict[str, float]:
    q = rng.normal(size=4)
    q *= rng.uniform(0.999, 1.001) / np.linalg.norm(q)  # also a little off unit norm
    w = rng.normal(scale=2.0, size=3)
    return {
        **dict(zip(("q1", "q2", "q3", "q4"), map(float, q), strict=True)),
        **dict(zip(("wx", "wy", "wz"), map(float, w), strict=True)),
    }


def run_torque(fmu, params, input_seq, times, outputs: list[str] = TORQUE_OUTPUTS) -> np.ndarray:
    """The outputs of a direct-feedthrough unit (LorentzTorque, EnvironmentTorques) before and
    after each step between the ``times``, for the inputs of ``input_seq``."""
    rows = []
    with FmuInstance(fmu, "torque") as u:
        u.initialize(float(times[0]), values=params)
        for k, inputs in enumerate(input_seq):
            u.set(inputs)
            rows.append(u.get(outputs))  # direct feedthrough, at times[k]
            assert u.do_step(float(times[k]), float(times[k + 1] - times[k])) == OK
            rows.append(u.get(outputs))  # at times[k + 1], same inputs
    return np.array(rows)


def assert_agree(native: np.ndarray, python: np.ndarray, names: list[str]) -> None:
    assert native.shape == python.shape
    scale = np.abs(python).max(axis=0)
    scale[scale == 0.0] = 1.0
    rel = np.abs(native - python).max(axis=0) / scale
    worst = int(np.argmax(rel))
    print(f"largest relative difference {rel.max():.2e} ({names[worst]})")
    assert rel.max() <= AGREEMENT_REL_TOL, f"{names[worst]}: relative difference {rel[worst]:.3e}"


@pytest.mark.parametrize("model", [1, 2])
def test_torque_unit_matches_python_for_random_parameters_and_inputs(model, native_torque, torque_fmu):
    rng = np.random.default_rng(1100 + model)
    for _ in range(6):
        params = random_torque_parameters(rng, model)
        times = np.cumsum(np.concatenate([[rng.uniform(-100.0, 100.0)], rng.uniform(0.1, 500.0, size=8)]))
        inputs = [random_torque_inputs(rng) for _ in range(len(times) - 1)]
        # issue 14: the torque of the input Q_in half of the time (drawn last: the draws above
        # are the other tests' too)
        params["charge_from_input"] = bool(rng.integers(2))
        for values in inputs:
            values["Q_in"] = float(rng.choice([-1.0, 1.0]) * 10 ** rng.uniform(-7, 0))
        native = run_torque(native_torque, params, inputs, times)
        python = run_torque(torque_fmu, params, inputs, times)
        assert_agree(native, python, TORQUE_OUTPUTS)


def random_attitude_parameters(rng: np.random.Generator) -> dict[str, float]:
    while True:
        inertia = rng.uniform(0.5, 20.0, size=3)
        if all(inertia[i] + inertia[(i + 1) % 3] >= inertia[(i + 2) % 3] for i in range(3)):
            break
    q0 = rng.normal(size=4)
    w0 = rng.normal(scale=1.5, size=3)
    return {
        **dict(zip(("Ix", "Iy", "Iz"), map(float, inertia), strict=True)),
        **dict(zip(("q1_0", "q2_0", "q3_0", "q4_0"), map(float, q0), strict=True)),  # not normalized
        **dict(zip(("wx_0", "wy_0", "wz_0"), map(float, w0), strict=True)),
        "rtol": float(10 ** rng.uniform(-12, -7)),
        "atol": float(10 ** rng.uniform(-12, -7)),
        "max_step": float(rng.uniform(0.05, 10.0)),
    }


def run_attitude(fmu, params, input_seq, h) -> np.ndarray:
    rows = []
    with FmuInstance(fmu, "attitude") as u:
        u.initialize(0.0, values=params)
        rows.append(u.get(ATTITUDE_OUTPUTS))
        for k, inputs in enumerate(input_seq):
            u.set(inputs)
            assert u.do_step(k * h, h) == OK
            rows.append(u.get(ATTITUDE_OUTPUTS))
        rows.append([*rows[-1][:-1], u.get(["n_steps"])[0]])  # the integrator's step count too
    return np.array(rows, dtype=float)


def test_attitude_unit_matches_python_for_random_parameters_and_inputs(native_attitude, attitude_fmu):
    rng = np.random.default_rng(1111)
    for _ in range(5):
        params = random_attitude_parameters(rng)
        h = float(rng.uniform(0.05, 2.0))
        inputs = [
            {n: float(rng.normal(scale=0.01 if not n.startswith("d") else 0.002)) for n in rba._INPUTS}
            for _ in range(12)
        ]
        native = run_attitude(native_attitude, params, inputs, h)
        python = run_attitude(attitude_fmu, params, inputs, h)
        if sys.version_info < (3, 12):  # 3.12's sum() is compensated: q0's norm may differ by an ulp
            assert native[-1, -1] == python[-1, -1]  # the same internal steps: the same algorithm
        assert_agree(native[:-1], python[:-1], ATTITUDE_OUTPUTS)
