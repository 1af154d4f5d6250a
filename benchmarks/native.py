"""The native (C) units against the monolithic scipy reference, as ratios measured in one
run (issue 11): reference spinner, Q = 1 C, one orbit; the yardstick is the monolithic
scipy DOP853 reference at rtol = atol = 1e-10.

- native pair, the driver's default coupling scheme, step 0.1 s, under the native engine
  (the co-simulation loop in C, bit-identical to the Python master): torque-effect error
  (against the reference at rtol 1e-12) and wall time / the reference's; the same pair
  under the Python master beside it;
- the Python (pythonfmu) pair beside it (skip with --no-python: it takes a while);
- ChargedSpacecraft: torque-effect error over the orbit, and the wall time of one
  simulated day (communication step 10 s) / the reference's time for one orbit, with
  the unit's integrator at the yardstick's tolerance (rtol = atol = 1e-10) and at its
  default (1e-12);
- the native pair's cost per coupled step / the same (native) engine stepping two native
  no-op units with the same interfaces and scheme.

    python benchmarks/native.py [--stop 5989] [--no-python]

Timings on shared machines are noisy: read the ratios, and run it more than once.
"""

from __future__ import annotations

import argparse
import math
import tempfile
import time

import numpy as np
from lorentz_fmu.build import build_all
from lorentz_fmu.cosim import STATE_OUTPUTS, coupling, simulate
from lorentz_fmu.cosim.instance import OK, FmuInstance
from lorentz_fmu.native_build import build_native, build_noop
from lorentz_fmu.verification.accuracy import state_row, torque_effect_error
from lorentz_fmu.verification.monolithic import STATE, simulate_monolithic

COLS = [f"attitude.{v}" for v in STATE_OUTPUTS]
DAY = 86400.0  # s
STEP = 0.1  # s, the pair's communication step
CS_STEP = 10.0  # s, ChargedSpacecraft's communication step (examples/charged_spacecraft.toml)


def timed(fn):
    start = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - start


def pair(units, stop: float, step: float = STEP, engine: str = "python"):
    return simulate(
        units,
        coupling(),
        stop=stop,
        step=step,
        outputs=COLS,
        parameters={"torque": {"Q": 1.0}},
        engine=engine,
    )


def spacecraft(fmu, stop: float, tol: float) -> np.ndarray:
    """The state (q1..q4, wx, wy, wz) at stop, stepping with CS_STEP (and reading it each
    step), the unit's integrator at rtol = atol = tol."""
    with FmuInstance(fmu, "spacecraft") as u:
        u.initialize(0.0, values={"Q": 1.0, "rtol": tol, "atol": tol})
        vrs = [u.vr(n) for n in STATE]
        n = math.ceil(stop / CS_STEP - 1e-9)
        t = 0.0
        for k in range(n):
            h = min(CS_STEP, stop - t)
            assert u.do_step(t, h) == OK
            t = stop if k == n - 1 else (k + 1) * CS_STEP
            y = u.slave.getReal(vrs)
        return np.array(y)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--stop", type=float, default=5989.0, help="s, default one orbit")
    ap.add_argument("--no-python", action="store_true", help="skip the pythonfmu pair")
    args = ap.parse_args()
    t = np.array([0.0, args.stop])
    ref = state_row(simulate_monolithic(t, {"Q": 1.0}))
    free = state_row(simulate_monolithic(t, {"Q": 0.0}))
    _, mono = timed(lambda: simulate_monolithic(t, {"Q": 1.0}, rtol=1e-10, atol=1e-10))
    rows = [("monolithic scipy DOP853, rtol 1e-10", "", mono, 1.0)]
    with tempfile.TemporaryDirectory() as tmp:
        built = {p.stem: p for p in build_native(f"{tmp}/native")}
        lt, rba, cs = (built[m] for m in ("LorentzTorque", "RigidBodyAttitude", "ChargedSpacecraft"))
        native = {"attitude": rba, "torque": lt}
        res, pair_wall = timed(lambda: pair(native, args.stop, engine="native"))
        n_steps = len(res) - 1
        rows.append(
            (
                f"native pair, default scheme, h = {STEP} s, native engine",
                torque_effect_error(state_row(res), ref, free),
                pair_wall,
                pair_wall / mono,
            )
        )
        res_py, py_engine_wall = timed(lambda: pair(native, args.stop, engine="python"))
        assert res_py.tobytes() == res.tobytes(), "the engines disagree"
        rows.append(
            (
                f"native pair, default scheme, h = {STEP} s, Python engine",
                torque_effect_error(state_row(res_py), ref, free),
                py_engine_wall,
                py_engine_wall / mono,
            )
        )
        if not args.no_python:
            fmus = build_all(f"{tmp}/python")
            py = {"attitude": fmus[1], "torque": fmus[0]}
            res, py_wall = timed(lambda: pair(py, args.stop))
            rows.append(
                (
                    f"Python pair, default scheme, h = {STEP} s",
                    torque_effect_error(state_row(res), ref, free),
                    py_wall,
                    py_wall / mono,
                )
            )
        for tol in (1e-10, 1e-12):  # the yardstick's tolerance, and the unit's default
            y, cs_orbit = timed(lambda tol=tol: spacecraft(cs, args.stop, tol))
            err = torque_effect_error(y, ref, free)
            rows.append((f"ChargedSpacecraft rtol {tol:g}, one orbit", err, cs_orbit, cs_orbit / mono))
            _, cs_day = timed(lambda tol=tol: spacecraft(cs, DAY, tol))
            rows.append((f"ChargedSpacecraft rtol {tol:g}, one simulated DAY", "", cs_day, cs_day / mono))
        noop = build_noop(f"{tmp}/noop")
        _, floor = timed(lambda: pair(noop, args.stop, engine="native"))
    print(f"{'run':58s} {'torque-effect error':>20s} {'wall [s]':>10s} {'/ monolithic':>13s}")
    for name, err, wall, ratio in rows:
        e = f"{err:.2e}" if err != "" else ""
        print(f"{name:58s} {e:>20s} {wall:10.3f} {ratio:13.3f}")
    print(
        f"native pair per coupled step (native engine): {pair_wall / n_steps * 1e6:.1f} us; two native "
        f"no-op units, same engine and scheme: {floor / n_steps * 1e6:.1f} us; ratio {pair_wall / floor:.2f}"
    )


if __name__ == "__main__":
    main()
