"""The native units coupled: the reference scenario against the pythonfmu pair, and
ChargedSpacecraft against the monolithic scipy reference and the torque unit."""

import numpy as np
import pytest
from lorentz_fmu.cosim import STATE_OUTPUTS, coupling, simulate
from lorentz_fmu.cosim.instance import OK, FmuInstance
from lorentz_fmu.fmi import lorentz_torque as lt
from lorentz_fmu.verification.accuracy import torque_effect_error
from lorentz_fmu.verification.monolithic import STATE, simulate_monolithic

PAIR_REL_TOL = 1e-12  # 1, of each state component's largest magnitude: same operations, same order
# Two DOP853 integrations at rtol = atol = 1e-12 (native and scipy's) drift apart in the spin
# phase: allow 1e-13 of the angle turned, |wz| T (3.56 rad/s x 300 s = 1068 rad, so 1e-10).
PHASE_REL_TOL = 1e-13  # 1, of the angle turned
RATE_REL_TOL = 1e-12  # 1, of |w|
EFFECT_TOL = 1e-6  # 1, torque-effect error (accuracy.torque_effect_error), no coupling error left
STATE_COLS = [f"attitude.{v}" for v in STATE_OUTPUTS]
# the torque unit's outputs that ChargedSpacecraft has (not the charge-control ones, issue 14)
CS_TORQUE_OUTPUTS = [
    v.name for v in lt.VARIABLES if v.causality == "output" and v.name not in lt.CHARGE_CONTROL_VARIABLES
]


@pytest.mark.parametrize("stop", [120.0, pytest.param(600.0, marks=pytest.mark.slow)])
def test_reference_scenario_agrees_with_the_python_pair(
    stop, native_torque, native_attitude, torque_fmu, attitude_fmu
):
    def run(attitude, torque):
        res = simulate(
            {"attitude": attitude, "torque": torque},
            coupling(),
            stop=stop,
            step=0.1,
            parameters={"torque": {"Q": 1.0}},
            outputs=[*STATE_COLS, "torque.MX", "torque.MZ"],
        )
        return np.column_stack([res[c] for c in res.dtype.names])

    native, python = run(native_attitude, native_torque), run(attitude_fmu, torque_fmu)
    assert native.shape == python.shape == (round(stop / 0.1) + 1, 10)
    scale = np.abs(python).max(axis=0)
    assert (np.abs(native - python) <= PAIR_REL_TOL * scale).all()


def run_spacecraft(fmu, stop, step, params) -> tuple[np.ndarray, np.ndarray]:
    names = [*STATE, *CS_TORQUE_OUTPUTS]
    with FmuInstance(fmu, "spacecraft") as u:
        u.initialize(0.0, values=params)
        rows = [u.get(names)]
        n = round(stop / step)
        for k in range(n):
            assert u.do_step(k * step, step) == OK
            rows.append(u.get(names))
    return np.linspace(0.0, stop, n + 1), np.array(rows)


@pytest.mark.parametrize("model", [1, 2])
def test_charged_spacecraft_matches_the_monolithic_reference(model, native_spacecraft):
    params = {"Q": 1.0, "torque_model": model, "cx": 0.05 if model == 2 else 0.0}
    stop = 300.0
    t, rows = run_spacecraft(native_spacecraft, stop, 10.0, params)
    mono = simulate_monolithic(t, params)
    ref = np.column_stack([mono[f"attitude.{n}"] for n in STATE])
    got = rows[:, :7]
    wz = abs(ref[0, 6])
    assert np.abs(got[:, :4] - ref[:, :4]).max() <= PHASE_REL_TOL * wz * stop
    assert np.abs(got[:, 4:] - ref[:, 4:]).max() <= RATE_REL_TOL * np.abs(ref[:, 4:]).max()
    free = simulate_monolithic(t[[0, -1]], {**params, "Q": 0.0})
    free_row = np.array([free[f"attitude.{n}"][-1] for n in STATE])
    assert torque_effect_error(got[-1], ref[-1], free_row) <= EFFECT_TOL


@pytest.mark.parametrize(
    "sky",
    [
        {},
        # IGRF-14 with J2 at 2026-12-13T00:00Z, and the epoch's dipole at 1965-07-01T00:00Z
        {"jd0": 2461387.5, "field_model": 2, "nmax": 13, "orbit_model": 2},
        {"jd0": 2438942.5, "field_model": 3, "orbit_model": 2},
    ],
)
def test_charged_spacecraft_torque_outputs_are_the_torque_units(sky, native_spacecraft, native_torque):
    params = {"Q": 0.3, "torque_model": 2, "cy": -0.1, **sky}
    t, rows = run_spacecraft(native_spacecraft, 100.0, 10.0, params)
    outs = CS_TORQUE_OUTPUTS
    torque_params = {k: v for k, v in params.items() if k in {v.name for v in lt.VARIABLES}}
    with FmuInstance(native_torque, "torque") as u:
        u.initialize(0.0, values=torque_params)
        expected = []
        for k, row in enumerate(rows):
            u.set(dict(zip(STATE, row[:7], strict=True)))
            expected.append(u.get(outs))
            if k < len(rows) - 1:
                assert u.do_step(t[k], t[k + 1] - t[k]) == OK
    expected = np.array(expected)
    scale = np.abs(expected).max(axis=0)
    assert (np.abs(rows[:, 7:] - expected) <= PAIR_REL_TOL * scale).all()
