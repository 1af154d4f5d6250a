"""Coupled steps per second of the LorentzTorque-RigidBodyAttitude pair under the driver
(equatorial frame, Gauss-Seidel, torque held, 0.1 s steps, the reference spinner; see
benchmarks/coupling.py for the other schemes), and the ratio to the
same driver stepping two no-op pythonfmu units with the same interfaces, in the same
process: the floor of this architecture.

    python benchmarks/cosim_speed.py [--steps N] [--repeats R]

Timings on shared machines are noisy: read the ratio of medians over interleaved repeats.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

from lorentz_fmu.build import FmuTarget, build_unit
from lorentz_fmu.cosim import coupling, simulate

H = 0.1  # s


def coupled_rate(units: dict[str, Path], steps: int, charge: float | None) -> float:
    """Coupled steps per second over one run of ``steps`` steps (setup excluded as far as
    possible: a 1-step run's time is subtracted)."""
    params = {"torque": {"Q": charge}} if charge is not None else {}
    outputs = ["attitude.wz", "torque.MX"]

    def run(n: int) -> float:
        start = time.perf_counter()
        simulate(
            units,
            coupling("equatorial"),
            stop=n * H,
            step=H,
            parameters=params,
            outputs=outputs,
            scheme="hold",
        )
        return time.perf_counter() - start

    return steps / (run(steps) - run(1))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=3000)
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        real = {
            "attitude": build_unit(FmuTarget("fmi.rigid_body_attitude", "RigidBodyAttitude"), tmp),
            "torque": build_unit(FmuTarget("fmi.lorentz_torque", "LorentzTorque"), tmp),
        }
        noop = {
            "attitude": build_unit(FmuTarget("fmi.noop_rigid_body", "NoopRigidBodyAttitude"), tmp),
            "torque": build_unit(FmuTarget("fmi.noop_torque", "NoopLorentzTorque"), tmp),
        }
        real_rates, noop_rates = [], []
        for _ in range(args.repeats):
            real_rates.append(coupled_rate(real, args.steps, 1.0))
            noop_rates.append(coupled_rate(noop, args.steps, None))
    r, n = statistics.median(real_rates), statistics.median(noop_rates)
    print(f"coupled pair, equatorial frame, Gauss-Seidel, step {H} s ({args.steps} steps x {args.repeats})")
    print(f"  real units:  {r:8.0f} coupled steps/s ({1e6 / r:6.1f} us per step)")
    print(f"  no-op units: {n:8.0f} coupled steps/s ({1e6 / n:6.1f} us per step)")
    print(f"  cost ratio to the no-op floor: {n / r:.2f}")


if __name__ == "__main__":
    main()
