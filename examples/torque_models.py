"""The report's torque model (50)-(52) against the first-principles charge-moment model,
centred and with the charge centre 1 cm off the spin axis, on the reference spinner.

A charge of 1 C, far above a real satellite's 1e-7 to 1e-6 C, makes the effects visible.

    python examples/torque_models.py [--stop 600]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from lorentz_fmu.build import ensure_built
from lorentz_fmu.cosim import coupling, simulate

MODELS = {  # name -> LorentzTorque parameters
    "report (50)-(52)": {"torque_model": 1},
    "charge-moment, centred": {"torque_model": 2},
    "charge-moment, 1 cm offset in x": {"torque_model": 2, "cx": 0.01},
}
COLUMNS = ["torque.Mx", "torque.My", "torque.Mz", "attitude.wz", "attitude.HX", "attitude.HY", "attitude.HZ"]


def compare_torque_models(
    stop: float = 600.0, step: float = 0.1, charge: float = 1.0, build_dir: str | Path = "build"
) -> dict[str, dict[str, float]]:
    """Per model: RMS torque magnitude [N.m], and at the end, against the torque-free run,
    the spin-rate change [rad/s] and the angle of H [deg]."""
    ensure_built(build_dir)
    units = {
        "attitude": Path(build_dir) / "RigidBodyAttitude.fmu",
        "torque": Path(build_dir) / "LorentzTorque.fmu",
    }

    def run(params: dict) -> np.ndarray:
        return simulate(
            units,
            coupling("equatorial"),
            stop=stop,
            step=step,
            parameters={"torque": params},
            outputs=COLUMNS,
        )

    # Against the torque-free run: the spin rate nutates, torque or not.
    free = run({"Q": 0.0})
    H_free = np.array([free[c][-1] for c in COLUMNS[4:]])
    table = {}
    for name, params in MODELS.items():
        res = run({"Q": charge, **params})
        M = np.column_stack([res[c] for c in COLUMNS[:3]])
        H = np.array([res[c][-1] for c in COLUMNS[4:]])
        angle = np.arctan2(np.linalg.norm(np.cross(H_free, H)), H_free @ H)
        table[name] = {
            "rms_torque": float(np.sqrt((M**2).sum(axis=1).mean())),
            "delta_wz": float(res["attitude.wz"][-1] - free["attitude.wz"][-1]),
            "H_drift_deg": float(np.degrees(angle)),
        }
    return table


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--stop", type=float, default=600.0)
    args = ap.parse_args()
    print(f"{'model':34s} {'RMS |M| [N.m]':>14s} {'delta wz [rad/s]':>17s} {'H drift [deg]':>14s}")
    for name, row in compare_torque_models(args.stop).items():
        print(f"{name:34s} {row['rms_torque']:14.3e} {row['delta_wz']:17.3e} {row['H_drift_deg']:14.3e}")
