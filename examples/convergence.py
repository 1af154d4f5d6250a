"""Convergence of the coupling error with the communication step, for both torque frames
(with the torque held over each step, by default; see benchmarks/coupling.py for the other
schemes),
against the monolithic reference (the same equations in one scipy DOP853 integration).

The error is MODEL.md's: the co-simulated state minus the torque-free state, against the
same difference from the monolithic reference, relative to its largest component, at the
end of the run (reference spinner, Q = 1 C, 300 s).

    python examples/convergence.py [--plot convergence.png]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from lorentz_fmu.build import ensure_built
from lorentz_fmu.cosim import STATE_OUTPUTS, coupling, simulate
from lorentz_fmu.verification.accuracy import state_row, torque_effect_error
from lorentz_fmu.verification.monolithic import STATE, simulate_monolithic

STEPS = (0.4, 0.2, 0.1, 0.05, 0.025)


def convergence_study(
    steps=STEPS,
    frames=("body", "equatorial"),
    stop: float = 300.0,
    charge: float = 1.0,
    algorithm: str = "gauss-seidel",
    build_dir: str | Path = "build",
    scheme: str = "hold",
) -> dict:
    """{frame: {"steps": [...], "errors": [...], "slope": fitted order}} (errors in 1)."""
    ensure_built(build_dir)
    units = {
        "attitude": Path(build_dir) / "RigidBodyAttitude.fmu",
        "torque": Path(build_dir) / "LorentzTorque.fmu",
    }
    t = np.array([0.0, stop])
    mono = simulate_monolithic(t, {"Q": charge})
    free = simulate_monolithic(t, {"Q": 0.0})
    ref_end = np.array([mono[f"attitude.{n}"][-1] for n in STATE])
    free_end = np.array([free[f"attitude.{n}"][-1] for n in STATE])
    study = {}
    for frame in frames:
        errors = []
        for h in steps:
            res = simulate(
                units,
                coupling(frame),
                stop=stop,
                step=h,
                parameters={"torque": {"Q": charge}},
                outputs=[f"attitude.{v}" for v in STATE_OUTPUTS],
                algorithm=algorithm,
                scheme=scheme,
            )
            errors.append(torque_effect_error(state_row(res), ref_end, free_end))
        slope = float(np.polyfit(np.log(steps), np.log(errors), 1)[0])
        study[frame] = {"steps": list(steps), "errors": errors, "slope": slope}
    return study


def plot_study(study: dict, path: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4.2))
    for frame, row in study.items():
        ax.loglog(
            row["steps"], row["errors"], "o-", label=f"{frame}-frame torque held (order {row['slope']:.2f})"
        )
    h = np.array(study[next(iter(study))]["steps"])
    ax.loglog(h, h * study[next(iter(study))]["errors"][-1] / h[-1], "k:", lw=0.8, label="first order")
    ax.set_xticks(h, [f"{x:g}" for x in h])
    ax.xaxis.set_minor_locator(matplotlib.ticker.NullLocator())
    ax.set_xlabel("communication step h [s]")
    ax.set_ylabel("error of the torque's effect [1]")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize="small")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--plot", help="PNG to write (log-log)")
    args = ap.parse_args()
    study = convergence_study()
    print("| step h | " + " | ".join(f"{f}-frame torque, held" for f in study) + " |")
    print("|---|" + "---|" * len(study))
    for i, h in enumerate(STEPS):
        print(f"| {h:g} s | " + " | ".join(f"{study[f]['errors'][i]:.2%}" for f in study) + " |")
    print("| order | " + " | ".join(f"{study[f]['slope']:.2f}" for f in study) + " |")
    if args.plot:
        plot_study(study, args.plot)
