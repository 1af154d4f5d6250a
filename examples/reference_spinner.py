"""MODEL.md's reference spinner over one orbit, by fmpy-driven co-simulation of the two units.

python examples/reference_spinner.py [--charge 1.0] [--plot spinner.png]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from lorentz_fmu.api import run_scenario
from lorentz_fmu.plot import plot_columns, plot_coupled

HERE = Path(__file__).resolve().parent


def run_reference_spinner(
    stop: float = 5989.0,
    step: float = 0.1,
    charge: float | None = None,
    plot: str | None = None,
    build_dir: str | Path = "build",
) -> np.ndarray:
    """The coupled run of examples/reference_spinner.toml; returns the result array."""
    result = run_scenario(
        HERE / "reference_spinner.toml",
        stop_time=stop,
        step_size=step,
        start_values={"torque.Q": charge} if charge is not None else None,
        output=plot_columns(),
        build_dir=build_dir,
    )
    if plot:
        charged = "" if charge is None else f", Q = {charge:g} C"
        plot_coupled(result, plot, title=f"reference spinner{charged}")
    return result


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--charge", type=float, help="charge Q [C] (default: the scenario's 1e-6 C)")
    ap.add_argument("--plot", help="PNG to write")
    args = ap.parse_args()
    res = run_reference_spinner(charge=args.charge, plot=args.plot)
    H = np.column_stack([res[f"attitude.H{c}"] for c in "XYZ"])
    print(
        f"{len(res) - 1} steps; wz {res['attitude.wz'][0]:.9f} -> {res['attitude.wz'][-1]:.9f} rad/s; "
        f"|H| changed by {np.linalg.norm(H[-1]) / np.linalg.norm(H[0]) - 1:.3e} (relative)"
    )
