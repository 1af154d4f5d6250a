"""Higher-order coupling (issue 6): each scheme's convergence order against the monolithic
reference, and the accuracy target over an orbit. No timing here: speed is in benchmarks/."""

import functools

import numpy as np
import pytest
from lorentz_fmu.cosim import STATE_OUTPUTS, coupling, simulate
from lorentz_fmu.verification.accuracy import state_row, torque_effect_error
from lorentz_fmu.verification.monolithic import simulate_monolithic

COLS = [f"attitude.{v}" for v in STATE_OUTPUTS]


@pytest.fixture(scope="module")
def units(torque_fmu, attitude_fmu):
    return {"attitude": attitude_fmu, "torque": torque_fmu}


@functools.cache
def reference(stop: float) -> np.ndarray:
    """The monolithic state at ``stop`` (cached: several tests share it)."""
    return state_row(simulate_monolithic(np.array([0.0, stop]), {"Q": 1.0}))


def errors(units, scheme, frame, steps, stop):
    ref = reference(stop)
    # The torque-free state: the attitude unit alone, which the coupled run with Q = 0 equals to
    # 1e-12 (test_cosim.py), and far cheaper than a second monolithic run.
    free = state_row(
        simulate(units, coupling(), stop=stop, step=1.0, parameters={"torque": {"Q": 0.0}}, outputs=COLS)
    )
    return [
        torque_effect_error(
            state_row(
                simulate(
                    units,
                    coupling(frame),
                    stop=stop,
                    step=h,
                    parameters={"torque": {"Q": 1.0}},
                    outputs=COLS,
                    scheme=scheme,
                )
            ),
            ref,
            free,
        )
        for h in steps
    ]


@pytest.mark.parametrize(
    ("scheme", "steps", "order"),
    [
        ("extrapolate", (0.1, 0.05, 0.025), (1.7, 2.3)),  # second order
        ("predictor-corrector", (0.2, 0.1, 0.05), (1.8, 2.2)),  # second order
    ],
)
# The orders in the body frame take as long again; the default run checks the default frame.
@pytest.mark.parametrize("frame", [pytest.param("body", marks=pytest.mark.slow), "equatorial"])
def test_convergence_order_of_each_scheme(units, scheme, steps, order, frame):
    errs = errors(units, scheme, frame, steps, stop=300.0)
    slope = np.polyfit(np.log(steps), np.log(errs), 1)[0]
    assert order[0] <= slope <= order[1], (scheme, frame, errs)


def test_predictor_corrector_beats_the_zero_order_hold_tenfold(units):
    pc = errors(units, "predictor-corrector", "equatorial", (0.1,), stop=300.0)[0]
    hold = errors(units, "hold", "equatorial", (0.1,), stop=300.0)[0]
    assert pc < hold / 10


TARGET_AT_0_1_S = 0.005  # issue 6: at most 0.5% of the torque's effect over one orbit at h = 0.1 s


@pytest.mark.parametrize("stop", [300.0, pytest.param(5989.0, marks=pytest.mark.slow, id="one orbit")])
def test_accuracy_target_at_a_tenth_of_a_second(units, stop):
    # The target is stated over one orbit (slow); the default run holds 300 s to it.
    (err,) = errors(units, "predictor-corrector", "equatorial", (0.1,), stop=stop)
    assert err <= TARGET_AT_0_1_S


def test_schemes_need_rate_inputs_and_a_known_name(units):
    from lorentz_fmu.cosim import Connection

    with pytest.raises(ValueError, match="scheme = 'spline'"):
        simulate(units, coupling(), stop=1.0, step=0.1, scheme="spline")
    only_state = [Connection(f"attitude.{v}", f"torque.{v}") for v in STATE_OUTPUTS]
    with pytest.raises(ValueError, match="no connected input has a rate input"):
        simulate(units, only_state, stop=1.0, step=0.1, scheme="extrapolate")
