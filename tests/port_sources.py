"""Shared by the second-port tests (tests/cosim/test_port_two_sources.py and
tests/native/test_port_native.py): the two-source runs and their references."""

import functools

import numpy as np
from lorentz_fmu.cosim import STATE_OUTPUTS, Connection, coupling, simulate
from lorentz_fmu.verification.accuracy import state_row
from lorentz_fmu.verification.monolithic import simulate_monolithic

COLS = [f"attitude.{v}" for v in STATE_OUTPUTS]
# Large charges on purpose (MODEL.md "Sizes"), so that the torque visibly acts in 60 s; unround,
# so that Q1 x + Q2 x = (Q1 + Q2) x is not exact in floating point.
Q1, Q2 = 0.35, 0.9  # C
STOP, STEP = 60.0, 0.2  # s
# 1, of the torque effect (accuracy.torque_effect_error): the two runs differ only by the
# round-off of the summed torque (1e-16 of it) and what that does to the adaptive steps.
SPLIT_TOL = 1e-7
SECOND_PORT = ("MX2", "MY2", "MZ2", "dMX2dt", "dMY2dt", "dMZ2dt")


def two_sources(first: str = "t1", second: str = "t2") -> list[Connection]:
    """attitude with LorentzTorque ``first`` on MX..MZ and ``second`` on MX2..MZ2."""
    links = coupling(torque=first)
    links += [Connection(f"attitude.{v}", f"{second}.{v}") for v in STATE_OUTPUTS]
    links += [Connection(f"{second}.{v}", f"attitude.{v}2") for v in ("MX", "MY", "MZ")]
    return links


def split_run(attitude, torque, model, **kw) -> np.ndarray:
    units = {"attitude": attitude, "t1": torque, "t2": torque}
    params = {"t1": {"Q": Q1, "torque_model": model}, "t2": {"Q": Q2, "torque_model": model}}
    return simulate(units, two_sources(), stop=STOP, step=STEP, parameters=params, outputs=COLS, **kw)


def summed_run(attitude, torque, model, **kw) -> np.ndarray:
    units = {"attitude": attitude, "torque": torque}
    params = {"torque": {"Q": Q1 + Q2, "torque_model": model}}
    return simulate(units, coupling(), stop=STOP, step=STEP, parameters=params, outputs=COLS, **kw)


@functools.cache
def monolithic(model: int, charge: float) -> np.ndarray:
    return state_row(simulate_monolithic(np.array([0.0, STOP]), {"Q": charge, "torque_model": model}))
