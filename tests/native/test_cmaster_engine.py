"""The native engine (the co-simulation loop in C, native/master.c) against the Python
master: the same FMUs, the same arguments, the same result bits, the same failures."""

import numpy as np
import pytest
from lorentz_fmu.cosim import (
    FRAMES,
    STATE_OUTPUTS,
    CoSimulationError,
    coupling,
    simulate,
)
from lorentz_fmu.cosim.engines.native import choose_engine, simulate_native

OUTPUTS = [f"attitude.{v}" for v in STATE_OUTPUTS] + ["torque.Mx", "torque.MZ"]


@pytest.fixture(scope="module")
def native_units(native_torque, native_attitude):
    return {"attitude": native_attitude, "torque": native_torque}


@pytest.mark.parametrize("frame", sorted(FRAMES))
@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
@pytest.mark.parametrize("scheme", ["hold", "extrapolate", "predictor-corrector"])
def test_native_engine_is_bit_identical_to_the_python_master(native_units, frame, algorithm, scheme):
    # 600 s at 0.1 s of the reference spinner at Q = 1 C; a stop that is no whole number of
    # steps makes the last step shorter, as the Python master does.
    kw = dict(
        stop=600.05,
        step=0.1,
        outputs=OUTPUTS,
        parameters={"torque": {"Q": 1.0}},
        scheme=scheme,
        algorithm=algorithm,
    )
    python = simulate(native_units, coupling(frame), **kw)
    native = simulate_native(native_units, coupling(frame), **kw)
    assert python.dtype == native.dtype and python.shape == native.shape == (6002,)
    assert native["time"][-1] == 600.05
    # bit for bit, every column (NaN-safe: compare the bytes)
    assert python.tobytes() == native.tobytes()
    # and the run did something: the body turned and the torque acted
    assert max(np.ptp(native[f"attitude.q{k}"]) for k in range(1, 5)) > 0.1
    assert np.ptp(native["torque.Mx"]) > 0.0


def test_schemes_differ_so_the_identity_is_no_accident(native_units):
    kw = dict(stop=60.0, step=0.1, outputs=OUTPUTS, parameters={"torque": {"Q": 1.0}})
    runs = {
        s: simulate_native(native_units, coupling(), scheme=s, **kw) for s in ("hold", "predictor-corrector")
    }
    assert runs["hold"].tobytes() != runs["predictor-corrector"].tobytes()


def test_a_discarding_unit_fails_the_same_way_under_both_engines(native_units):
    # a huge charge spins the body up until a 0.5 s step needs more than 50 internal steps
    kw = dict(
        stop=200.0,
        step=0.5,
        parameters={"torque": {"Q": 1e6}, "attitude": {"max_steps": 50}},
        outputs=OUTPUTS,
    )
    errors = []
    for run in (simulate, simulate_native):
        with pytest.raises(CoSimulationError) as exc:
            run(native_units, coupling(), **kw)
        errors.append(exc.value)
    python, native = errors
    assert str(native).startswith("attitude (RigidBodyAttitude.fmu) returned Discard from fmi2DoStep at t = ")
    assert str(native) == str(python)
    assert len(native.result) > 2 and native.result.tobytes() == python.result.tobytes()


def test_a_bad_parameter_fails_in_initialization_under_both_engines(native_units):
    kw = dict(stop=10.0, step=0.1, parameters={"torque": {"Q": float("nan")}}, outputs=OUTPUTS)
    messages = []
    for run in (simulate, simulate_native):
        with pytest.raises(CoSimulationError) as exc:
            run(native_units, coupling(), **kw)
        assert len(exc.value.result) == 0
        messages.append(str(exc.value))
    assert messages[0] == messages[1] and "torque" in messages[1]


def test_progress_is_reported_after_every_step(native_units):
    seen = []
    simulate(
        native_units,
        coupling(),
        stop=1.0,
        step=0.1,
        engine="native",
        progress=lambda k, n: seen.append((k, n)),
    )
    assert seen == [(k, 10) for k in range(1, 11)]


def test_engine_choice(native_units, torque_fmu, attitude_fmu):
    python_units = {"attitude": attitude_fmu, "torque": torque_fmu}
    assert choose_engine("auto", native_units) == "native"
    assert choose_engine("auto", python_units) == "python"
    assert choose_engine("python", native_units) == "python"
    with pytest.raises(ValueError, match=r"engine = 'native' needs native FMUs.*unit attitude"):
        simulate(python_units, coupling(), stop=1.0, step=0.1, engine="native")
    with pytest.raises(ValueError, match=r"engine = 'c' is not one of \('python', 'native', 'auto'\)"):
        simulate(native_units, coupling(), stop=1.0, step=0.1, engine="c")


def test_an_exception_in_progress_ends_the_run_as_in_python(native_units):
    def progress(k, n):
        if k == 3:
            raise KeyError("stop here")

    for engine in ("python", "native"):
        with pytest.raises(KeyError, match="stop here"):
            simulate(native_units, coupling(), stop=1.0, step=0.1, engine=engine, progress=progress)
