"""The attitude unit's second N-frame torque port in the native build: the same physics as
one port with the summed torque, under the native engine (the C loop) bit-identical to the
Python master for every scheme, and the same discard message as the pythonfmu unit."""

import math

import numpy as np
import pytest
from lorentz_fmu.cosim.instance import DISCARD, FmuInstance
from lorentz_fmu.fmi import rigid_body_attitude as rba
from lorentz_fmu.verification.accuracy import state_row, torque_effect_error
from port_sources import (
    COLS,
    Q1,
    SPLIT_TOL,
    STEP,
    STOP,
    monolithic,
    split_run,
    summed_run,
)


@pytest.mark.parametrize("scheme", ["hold", "extrapolate", "predictor-corrector"])
def test_two_native_torque_units_equal_one_with_the_summed_charge(native_attitude, native_torque, scheme):
    free, first_only = monolithic(1, 0.0), monolithic(1, Q1)
    split = split_run(native_attitude, native_torque, 1, scheme=scheme, engine="native")
    summed = summed_run(native_attitude, native_torque, 1, scheme=scheme, engine="native")
    assert torque_effect_error(state_row(split), state_row(summed), free) < SPLIT_TOL
    assert torque_effect_error(state_row(split), first_only, free) > 0.5  # the second port acts
    # the C loop steps three units and both ports' ramps exactly as the Python master does
    python = split_run(native_attitude, native_torque, 1, scheme=scheme, engine="python")
    assert python.tobytes() == split.tobytes()


def test_the_native_three_unit_run_agrees_with_the_python_build(
    native_attitude, native_torque, attitude_fmu, torque_fmu
):
    native = split_run(native_attitude, native_torque, 2, scheme="predictor-corrector")
    python = split_run(attitude_fmu, torque_fmu, 2, scheme="predictor-corrector")
    a, b = (np.column_stack([r[c] for c in COLS]) for r in (native, python))
    assert a.shape == b.shape == (round(STOP / STEP) + 1, len(COLS))
    assert np.abs(a - b).max() <= 1e-12 * np.abs(b).max()  # the cross-build bound of the units


@pytest.mark.parametrize("name", ["MY2", "dMZ2dt"])
def test_a_non_finite_second_port_is_discarded_with_the_same_message(native_attitude, attitude_fmu, name):
    messages = []
    for fmu in (native_attitude, attitude_fmu):
        with FmuInstance(fmu, "attitude") as u:
            u.initialize(0.0)
            u.set({name: math.inf})
            assert u.do_step_status(0.0, 0.1) == DISCARD
            (record,) = u.problems()
            messages.append(record.message)
            u.set({name: 0.0})  # the state is unchanged: the step is redone
            assert u.do_step_status(0.0, 0.1) < DISCARD
    assert messages[0] == messages[1]
    assert f"'{name}': inf" in messages[0] and all(f"'{n}'" in messages[0] for n in rba._INPUTS)


def test_the_second_port_is_unused_by_the_fused_unit(native_spacecraft):
    with FmuInstance(native_spacecraft, "cs") as u:
        assert not any(n in u.variables for n in ("MX2", "dMX2dt"))
