"""Accuracy against cost of the coupling schemes, for the reference spinner with Q = 1 C
over one orbit (issue 6).

For each scheme (hold, extrapolate, predictor-corrector), torque frame (body, equatorial)
and communication step: the error of the torque's effect against the monolithic reference
(rtol 1e-12), the wall time, coupled steps per second, the cost per step as a ratio to the
same driver stepping two no-op pythonfmu units (the floor), and the wall time as a ratio
to the monolithic scipy reference at rtol 1e-10, all measured in this process.

    python benchmarks/coupling.py [--stop 5989] [--plot coupling.png]

Timings on shared machines are noisy: read the ratios.
"""

from __future__ import annotations

import argparse
import tempfile
import time

import numpy as np
from lorentz_fmu.build import FmuTarget, build_unit
from lorentz_fmu.cosim import STATE_OUTPUTS, coupling, simulate
from lorentz_fmu.verification.accuracy import state_row, torque_effect_error
from lorentz_fmu.verification.monolithic import simulate_monolithic

COLS = [f"attitude.{v}" for v in STATE_OUTPUTS]
RUNS = [
    (scheme, frame, h)
    for scheme in ("hold", "extrapolate", "predictor-corrector")
    for frame in ("body", "equatorial")
    for h in (0.4, 0.2, 0.1)
] + [("predictor-corrector", "equatorial", 0.02)]


def timed(fn):
    start = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - start


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--stop", type=float, default=5989.0, help="s, default one orbit")
    ap.add_argument("--plot", help="PNG of error against wall time")
    args = ap.parse_args()
    t = np.array([0.0, args.stop])
    ref = state_row(simulate_monolithic(t, {"Q": 1.0}))
    free = state_row(simulate_monolithic(t, {"Q": 0.0}))
    _, mono_time = timed(lambda: simulate_monolithic(t, {"Q": 1.0}, rtol=1e-10, atol=1e-10))
    with tempfile.TemporaryDirectory() as tmp:
        units = {
            "attitude": build_unit(FmuTarget("fmi.rigid_body_attitude", "RigidBodyAttitude"), tmp),
            "torque": build_unit(FmuTarget("fmi.lorentz_torque", "LorentzTorque"), tmp),
        }
        noop = {
            "attitude": build_unit(FmuTarget("fmi.noop_rigid_body", "NoopRigidBodyAttitude"), tmp),
            "torque": build_unit(FmuTarget("fmi.noop_torque", "NoopLorentzTorque"), tmp),
        }
        n_floor = 20000
        _, floor_time = timed(
            lambda: simulate(noop, coupling(), stop=n_floor * 0.1, step=0.1, outputs=COLS[:1], scheme="hold")
        )
        floor = floor_time / n_floor
        rows = []
        for scheme, frame, h in RUNS:
            start = time.perf_counter()
            res = simulate(
                units,
                coupling(frame),
                stop=args.stop,
                step=h,
                outputs=COLS,
                parameters={"torque": {"Q": 1.0}},
                scheme=scheme,
            )
            wall = time.perf_counter() - start
            n = len(res) - 1
            err = torque_effect_error(state_row(res), ref, free)
            rows.append((scheme, frame, h, err, wall, n / wall, wall / n / floor, wall / mono_time))
            print(f"  {scheme} {frame} {h} s done", flush=True)
    print(
        f"\nreference spinner, Q = 1 C, {args.stop:g} s; monolithic scipy DOP853 at rtol 1e-10: "
        f"{mono_time:.1f} s; no-op floor: {floor * 1e6:.1f} us per coupled step\n"
    )
    print(
        "| scheme | frame | step | error of the torque's effect | wall time | steps/s | cost / floor | "
        "time / monolithic |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for scheme, frame, h, err, wall, rate, cost, vs_mono in rows:
        print(
            f"| {scheme} | {frame} | {h:g} s | {err:.3%} | {wall:.1f} s | {rate:.0f} | {cost:.1f} "
            f"| {vs_mono:.2f} |"
        )
    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(6.5, 4.5))
        for scheme in ("hold", "extrapolate", "predictor-corrector"):
            for frame, marker in (("body", "s"), ("equatorial", "o")):
                pts = [(r[4], r[3]) for r in rows if r[0] == scheme and r[1] == frame]
                if pts:
                    w, e = zip(*sorted(pts), strict=True)
                    ax.loglog(w, e, marker + "-", label=f"{scheme}, {frame}")
        ax.axvline(mono_time, color="k", ls=":", lw=0.8, label="monolithic, rtol 1e-10")
        ax.axhline(0.005, color="0.5", ls="--", lw=0.8, label="target 0.5%")
        ax.set_xlabel("wall time for one orbit [s]")
        ax.set_ylabel("error of the torque's effect [1]")
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize="x-small")
        fig.tight_layout()
        fig.savefig(args.plot, dpi=110)


if __name__ == "__main__":
    main()
