"""Output intervals in the native engine (decimated inside the C loop): the rows the
every-step run has at the kept steps, bit for bit, and the same rows as the Python
master; an interruption's rows end at the step it stopped after."""

import os
import signal

import numpy as np
import pytest
from lorentz_fmu.cosim import InterruptedRunError, SignalLatch, coupling, simulate

OUTPUTS = ["attitude.wz", "attitude.HX", "attitude.q4", "torque.MX"]
STOP, STEP = 5.0, 0.1  # 50 steps


@pytest.fixture(scope="module")
def native_units(native_torque, native_attitude):
    return {"attitude": native_attitude, "torque": native_torque}


def run(units, engine, every, **kw):
    return simulate(
        units,
        coupling(),
        stop=STOP,
        step=STEP,
        parameters={"torque": {"Q": 1.0}},
        outputs=OUTPUTS,
        engine=engine,
        output_every=every,
        **kw,
    )


def as_rows(a):
    return a.view(np.float64).reshape(len(a), -1)


@pytest.fixture(scope="module")
def full(native_units):
    return run(native_units, "python", 1)


@pytest.mark.parametrize("every", [7, 50, 60])
def test_the_c_loop_keeps_the_same_rows_as_the_python_master(native_units, full, every):
    kept = sorted({*range(0, 51, every), 50})
    native = run(native_units, "native", every)
    assert np.array_equal(as_rows(native), as_rows(full[kept]))
    assert np.array_equal(as_rows(native), as_rows(run(native_units, "python", every)))


@pytest.mark.parametrize("engine", ["python", "native"])
def test_an_interrupted_decimated_run_ends_at_the_step_it_stopped_after(native_units, full, engine):
    def progress(k, n):
        if k == 23:
            os.kill(os.getpid(), signal.SIGINT)

    with SignalLatch((signal.SIGINT,)) as latch, pytest.raises(InterruptedRunError) as exc:
        run(native_units, engine, 10, interrupt=latch, progress=progress)
    assert np.array_equal(as_rows(exc.value.result), as_rows(full[[0, 10, 20, 23]]))
