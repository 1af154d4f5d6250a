"""Output intervals and selected outputs in the Python master and the API: a decimated run
is the every-step run's rows at the chosen steps (decimation changes what is kept, never
the dynamics), with the start and stop rows always there."""

import math
import os
import signal

import numpy as np
import pytest
from lorentz_fmu import api
from lorentz_fmu.cosim import InterruptedRunError, SignalLatch, result_rows, steps_per_output
from lorentz_fmu.derived import with_derived

STOP, STEP = 3.0, 0.1  # 30 steps
COLS = ["attitude.wz", "attitude.HX", "torque.MX"]


@pytest.fixture(scope="module")
def units(torque_fmu, attitude_fmu):
    return {"attitude": attitude_fmu, "torque": torque_fmu}


@pytest.fixture(scope="module")
def full(units):
    return api.simulate(units, stop_time=STOP, step_size=STEP, output=COLS, start_values={"torque.Q": 1.0})


def as_rows(a):
    return a.view(np.float64).reshape(len(a), -1)


@pytest.mark.parametrize(
    ("interval", "kept"),
    [
        (0.7, [0, 7, 14, 21, 28, 30]),  # seconds, fmpy's meaning; 30 is no multiple of 7: the stop row
        ("7 steps", [0, 7, 14, 21, 28, 30]),
        ("1 s", [0, 10, 20, 30]),
        ("0.1 s", list(range(31))),
        (3.0, [0, 30]),
    ],
)
def test_a_decimated_run_is_the_full_runs_rows(units, full, interval, kept):
    got = api.simulate(
        units,
        stop_time=STOP,
        step_size=STEP,
        output=COLS,
        start_values={"torque.Q": 1.0},
        output_interval=interval,
    )
    assert got.dtype.names == full.dtype.names
    assert np.array_equal(as_rows(got), as_rows(full[kept]))  # bit for bit


def test_an_interrupted_decimated_run_ends_with_the_step_it_stopped_after(units, full):
    def progress(k, n):
        if k == 10:
            os.kill(os.getpid(), signal.SIGINT)

    with SignalLatch((signal.SIGINT,)) as latch, pytest.raises(InterruptedRunError) as exc:
        api.simulate(
            units,
            stop_time=STOP,
            step_size=STEP,
            output=COLS,
            start_values={"torque.Q": 1.0},
            output_interval="4 steps",
            interrupt=latch,
            progress=progress,
        )
    assert np.array_equal(as_rows(exc.value.result), as_rows(full[[0, 4, 8, 10]]))


def test_derived_outputs_are_computed_from_the_recorded_momentum(units):
    cols = ["attitude.spin_drift", "attitude.spin_rate", "torque.MX"]
    got = api.simulate(units, stop_time=STOP, step_size=STEP, output=cols, output_interval="10 steps")
    assert got.dtype.names == ("time", *cols)
    sources = ["attitude.HX", "attitude.HY", "attitude.HZ", "attitude.T_rot"]
    plain = api.simulate(units, stop_time=STOP, step_size=STEP, output=sources, output_interval="10 steps")
    want = with_derived(plain)
    for c in cols[:2]:
        assert np.array_equal(got[c], want[c]), c


@pytest.mark.parametrize(
    ("interval", "text"),
    [
        (0.25, r"output interval = 0.25 s must be a positive whole multiple of the step = 0.1 s"),
        (0.05, r"whole multiple"),
        (-1.0, r"must be positive"),
        ("2.5 steps", r"a number of steps must be whole"),
        ("10 m", r"output_interval = '10 m' must be a number of seconds or a number with one of s, min"),
        (True, r"output_interval = True must be"),
    ],
)
def test_bad_intervals_are_refused_before_the_run(units, interval, text):
    with pytest.raises(ValueError, match=text):
        api.simulate(units, stop_time=STOP, step_size=STEP, output_interval=interval)


def test_row_counts():
    assert result_rows(0.0, 3.0, 0.1) == 31
    assert result_rows(0.0, 3.0, 0.1, 7) == 6  # start, 7, 14, 21, 28, 30
    assert result_rows(0.0, 3.0, 0.1, 30) == 2
    assert result_rows(0.0, 3.0, 0.1, 1000) == 2
    assert math.isinf(result_rows(0.0, math.inf, 0.1, 10))
    assert steps_per_output(60.0, 0.1) == 600  # 600.0000000000001 in floating point
    assert steps_per_output(2592000.0, 10.0) == 259200


def test_a_unit_in_start_values_is_its_declared_unit(units):
    pair = {"torque.inc": "25 deg", "torque.a": "7128.137 km", "attitude.wz_0": "34 rpm"}
    si = {"torque.inc": math.radians(25), "torque.a": 7128137.0, "attitude.wz_0": 34 * 2 * math.pi / 60}
    a = api.simulate(units, stop_time=0.3, step_size=STEP, output=COLS, start_values=pair)
    b = api.simulate(units, stop_time=0.3, step_size=STEP, output=COLS, start_values=si)
    assert np.allclose(as_rows(a), as_rows(b), rtol=1e-14, atol=0.0)
    with pytest.raises(
        ValueError, match=r"torque\.inc = '25 m': 'm' is not a unit .*declared in rad; units: rad, deg"
    ):
        api.simulate(units, stop_time=0.3, step_size=STEP, start_values={"torque.inc": "25 m"})


def test_libcosim_keeps_every_kth_row(fmu_dir):
    pytest.importorskip("libcosimpy")
    from lorentz_fmu.cosim.engines.libcosim import simulate_libcosim

    ssp, cols = fmu_dir / "ChargedSpacecraft.ssp", ["attitude.wz", "torque.MX"]
    full = simulate_libcosim(ssp, stop=1.0, step=0.1, outputs=cols)
    some = simulate_libcosim(ssp, stop=1.0, step=0.1, outputs=cols, output_every=3)
    assert np.array_equal(as_rows(some), as_rows(full[[0, 3, 6, 9, 10]]))
