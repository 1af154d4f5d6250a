"""The co-simulation driver and the coupled pair, against the attitude unit alone, the
monolithic reference and a conservation law (MODEL.md, reading 4)."""

import numpy as np
import pytest
from fmpy.util import write_csv
from lorentz_fmu.cosim import STATE_OUTPUTS, Connection, CoSimulationError, coupling, simulate
from lorentz_fmu.cosim.instance import FmuInstance
from lorentz_fmu.verification.accuracy import state_row, torque_effect_error
from lorentz_fmu.verification.monolithic import STATE, simulate_monolithic, torque_function

STATE_COLS = [f"attitude.{v}" for v in STATE_OUTPUTS]


@pytest.fixture(scope="module")
def units(torque_fmu, attitude_fmu):
    return {"attitude": attitude_fmu, "torque": torque_fmu}


def test_zero_charge_coupled_run_equals_the_attitude_unit_alone(units, attitude_fmu):
    res = simulate(
        units,
        coupling("equatorial"),
        stop=60.0,
        step=0.1,
        parameters={"torque": {"Q": 0.0}},
        outputs=STATE_COLS,
    )
    with FmuInstance(attitude_fmu, "alone") as u:
        u.initialize(0.0)
        alone = [u.get(list(STATE_OUTPUTS))]
        for k in range(600):
            assert u.do_step(0.1 * k, 0.1) == 0
            alone.append(u.get(list(STATE_OUTPUTS)))
    coupled = np.column_stack([res[c] for c in STATE_COLS])
    assert np.abs(coupled - np.array(alone)).max() <= 1e-12


def test_every_input_sees_its_sources_initial_output(units):
    # Row 0 is after initialization: the torque unit has the attitude's initial state and
    # the attitude unit the torque of that state (no zero-filled first step).
    res = simulate(
        units,
        coupling("equatorial"),
        stop=1.0,
        step=0.5,
        parameters={"torque": {"Q": 1.0}},
        outputs=["torque.MX", "torque.MY", "torque.MZ", "attitude.q4", "attitude.wz"],
    )
    w0 = (0.01, 0.02, 3.56)
    M_B = np.array(torque_function({"Q": 1.0})(0.0, (0.0, 0.0, 0.0, 1.0), w0))
    assert np.allclose(
        [res["torque.MX"][0], res["torque.MY"][0], res["torque.MZ"][0]], M_B, rtol=1e-12, atol=0
    )
    assert res.dtype.names[0] == "time" and res["time"][-1] == 1.0


def test_result_is_an_fmpy_style_array(units, tmp_path):
    res = simulate(units, coupling("body"), stop=1.0, step=0.25, outputs=["attitude.wz", "torque.Mx"])
    assert res.dtype.names == ("time", "attitude.wz", "torque.Mx")
    write_csv(str(tmp_path / "r.csv"), res)
    assert (tmp_path / "r.csv").read_text().startswith('"time","attitude.wz","torque.Mx"')
    # fmpy.util.plot_result draws with plotly (its image export needs a browser, not here):
    from fmpy.util import create_plotly_figure

    figure = create_plotly_figure(res)
    assert {trace.name for trace in figure.data} == {"attitude.wz", "torque.Mx"}


def test_a_discarding_unit_stops_the_run_with_its_reason_and_the_rows_so_far(units):
    # A work limit of 50 internal steps per doStep: a huge charge (1e6 C) spins the body
    # up until a 0.5 s step needs more, a few steps into the run.
    with pytest.raises(CoSimulationError) as exc:
        simulate(
            units,
            coupling("equatorial"),
            stop=200.0,
            step=0.5,
            parameters={"torque": {"Q": 1e6}, "attitude": {"max_steps": 50}},
            outputs=STATE_COLS,
        )
    msg = str(exc.value)
    assert msg.startswith("attitude (RigidBodyAttitude.fmu) returned Discard from fmi2DoStep at t = ")
    assert "50 internal steps without reaching" in msg
    rows = exc.value.result
    t_fail = float(msg.split("t = ")[1].split(" s")[0])
    assert len(rows) > 2 and rows["time"][-1] == pytest.approx(t_fail)
    assert np.isfinite(rows["attitude.wz"]).all()


def test_a_bad_parameter_stops_the_run_before_any_step(units):
    with pytest.raises(CoSimulationError) as exc:
        simulate(units, coupling(), stop=1.0, step=0.1, parameters={"torque": {"e": 1.5}})
    msg = str(exc.value)
    assert "torque (LorentzTorque.fmu) failed in initialization" in msg and "e = 1.5" in msg
    assert len(exc.value.result) == 0


@pytest.mark.parametrize(
    ("kwargs", "text"),
    [
        ({"step": -0.1}, "step = -0.1 s must be positive"),
        ({"stop": 0.0}, "stop = 0.0 s must be finite and after start"),
        ({"algorithm": "newton"}, "algorithm = 'newton'"),
        ({"parameters": {"tork": {"Q": 1}}}, "unknown unit 'tork'"),
        ({"outputs": ["attitude.nope"]}, "has no variable 'nope'"),
        ({"connections": [Connection("torque.Mx", "attitude.q1")]}, "attitude.q1 is an output, not an input"),
    ],
)
def test_driver_rejects_bad_arguments_with_a_message(units, kwargs, text):
    args = {"units": units, "connections": coupling(), "stop": 1.0, "step": 0.1, **kwargs}
    with pytest.raises((ValueError, KeyError)) as exc:
        simulate(**args)
    assert text in str(exc.value)


def test_jacobi_converges_to_the_same_solution(units):
    common = {"stop": 60.0, "parameters": {"torque": {"Q": 1.0}}, "outputs": STATE_COLS}
    t = np.array([0.0, 60.0])
    ref = state_row(simulate_monolithic(t, {"Q": 1.0}))
    free = state_row(simulate_monolithic(t, {"Q": 0.0}))
    errors = [
        torque_effect_error(
            state_row(simulate(units, coupling(), step=h, algorithm="jacobi", **common)), ref, free
        )
        for h in (0.1, 0.05)
    ]
    assert errors[1] < 0.6 * errors[0]


ORDER_RANGE = (0.8, 1.2)


def test_coupling_error_is_first_order_and_smaller_in_the_equatorial_frame(fmu_dir, examples):
    study = examples.convergence.convergence_study(steps=(0.2, 0.1, 0.05), build_dir=fmu_dir)
    for frame, row in study.items():
        assert ORDER_RANGE[0] <= row["slope"] <= ORDER_RANGE[1], (frame, row)
    for body, equatorial in zip(study["body"]["errors"], study["equatorial"]["errors"], strict=True):
        assert equatorial < body
    # MODEL.md's prototype: 18% (body) and 2.5% (equatorial) at 0.1 s over 300 s
    assert study["body"]["errors"][1] == pytest.approx(0.18, abs=0.01)
    assert study["equatorial"]["errors"][1] == pytest.approx(0.025, abs=0.002)


MONOLITHIC_ENERGY_TOL = 1e-10  # relative, at rtol = atol = 1e-12 over an orbit


@pytest.mark.parametrize("stop", [1000.0, pytest.param(5989.0, marks=pytest.mark.slow, id="one orbit")])
def test_report_torque_does_no_work_when_the_earth_does_not_turn(units, stop):
    # Reading 4: with omega_earth = 0 the torque W × (S β_B) is perpendicular to W.
    params = {"Q": 1.0, "torque_model": 1, "omega_earth": 0.0}
    t = np.linspace(0.0, stop, 7)
    mono = simulate_monolithic(t, params)
    w = np.column_stack([mono[f"attitude.{n}"] for n in STATE[4:]])
    inertia = np.array([8.5, 9.1, 12.4])
    T = 0.5 * (inertia * w**2).sum(axis=1)
    assert np.abs(T / T[0] - 1).max() < MONOLITHIC_ENERGY_TOL

    def drifts(step):  # with the torque held over each step, as the acceptance states it
        res = simulate(
            units,
            coupling("equatorial"),
            stop=stop,
            step=step,
            parameters={"torque": params},
            scheme="hold",
            outputs=["attitude.T_rot", "attitude.HX", "attitude.HY", "attitude.HZ"],
        )
        H = np.column_stack([res[f"attitude.H{c}"] for c in "XYZ"])
        dH = np.linalg.norm(H[-1] - H[0]) / np.linalg.norm(H[0])
        dT = abs(res["attitude.T_rot"][-1] / res["attitude.T_rot"][0] - 1)
        return dT, dH

    (dT_coarse, dH_coarse), (dT_fine, dH_fine) = drifts(0.4), drifts(0.2)
    assert dH_fine > 1e-3 * stop / 5989.0  # the angular momentum does change (5e-3 over an orbit)
    assert dT_fine <= 1e-4 * dH_fine and dT_coarse <= 1e-4 * dH_coarse
    assert dT_fine < dT_coarse  # the held torque's work is a coupling error: it shrinks with the step
