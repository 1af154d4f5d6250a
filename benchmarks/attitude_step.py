"""Cost of one torque-free 0.1 s communication step of RigidBodyAttitude for the reference
spinner, as a ratio to a no-op pythonfmu unit with the same interface, stepped the same way
(doStep, then getReal of the seven state outputs) in the same process.

    python benchmarks/attitude_step.py [--steps N] [--repeats R]

Timings on shared machines are noisy: the ratio of medians over interleaved repeats is
the number to read, not the absolute times.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time

from lorentz_fmu.build import FmuTarget, build_unit
from lorentz_fmu.cosim.instance import FmuInstance

STATE = ["q1", "q2", "q3", "q4", "wx", "wy", "wz"]
H = 0.1  # s, the communication step


def time_steps(unit: FmuInstance, t0: float, n: int) -> float:
    """s per step: doStep(t, H) then getReal of the state outputs, n times."""
    slave = unit.slave
    vrs = [unit.vr(name) for name in STATE]
    t = t0
    start = time.perf_counter()
    for _ in range(n):
        slave.doStep(t, H)
        slave.getReal(vrs)
        t += H
    return (time.perf_counter() - start) / n


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=2000, help="communication steps per timing")
    ap.add_argument("--repeats", type=int, default=7, help="interleaved repeats")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        real_fmu = build_unit(FmuTarget("fmi.rigid_body_attitude", "RigidBodyAttitude"), tmp)
        noop_fmu = build_unit(FmuTarget("fmi.noop_rigid_body", "NoopRigidBodyAttitude"), tmp)
        with FmuInstance(real_fmu, "attitude") as real, FmuInstance(noop_fmu, "noop") as noop:
            real.initialize(0.0)
            noop.initialize(0.0)
            t_real = t_noop = 0.0
            real_times, noop_times = [], []
            for _ in range(args.repeats):
                real_times.append(time_steps(real, t_real, args.steps))
                t_real += args.steps * H
                noop_times.append(time_steps(noop, t_noop, args.steps))
                t_noop += args.steps * H
            internal = real.get(["n_steps"])[0] / (args.repeats * args.steps)
    r, n = statistics.median(real_times), statistics.median(noop_times)
    print(f"RigidBodyAttitude, reference spinner, torque-free, communication step {H} s")
    print(f"  internal DOP853 steps per communication step: {internal:.3f}")
    print(f"  cost per step: {r * 1e6:.1f} us (no-op unit: {n * 1e6:.1f} us)")
    print(f"  ratio to the no-op unit: {r / n:.2f}")


if __name__ == "__main__":
    main()
