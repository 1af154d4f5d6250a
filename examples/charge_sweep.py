"""How much charge would it take? A log sweep of Q on the reference spinner over one orbit:
the change of spin rate and the drift of the spin axis (the direction of H in N).

A real satellite charges to 1e-7 to 1e-6 C (MODEL.md): the sweep shows that this does
nothing measurable, and which charge would matter. The communication step of 0.5 s
(equatorial frame, default predictor-corrector) keeps the sweep quick; it costs a few
percent of the torque's effect (benchmarks/coupling.py), irrelevant on a log scale.

    python examples/charge_sweep.py [--plot sweep.png]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from lorentz_fmu.build import ensure_built
from lorentz_fmu.cosim import coupling, simulate

COLUMNS = ["attitude.wz", "attitude.HX", "attitude.HY", "attitude.HZ"]
CHARGES = tuple(10.0 ** np.arange(-7, 2))  # C, 1e-7 to 10


def sweep_charge(
    charges=CHARGES,
    stop: float = 5989.0,
    step: float = 0.5,
    build_dir: str | Path = "build",
) -> np.ndarray:
    """Structured array per charge: Q [C], the change of spin rate delta_wz [rad/s] and the
    angle drift_deg [deg] between the final angular momentum and the torque-free one's
    (which is also the initial one: torque-free, H is conserved)."""
    ensure_built(build_dir)
    units = {
        "attitude": Path(build_dir) / "RigidBodyAttitude.fmu",
        "torque": Path(build_dir) / "LorentzTorque.fmu",
    }
    out = np.zeros(len(charges), dtype=[("Q", float), ("delta_wz", float), ("drift_deg", float)])

    def final_state(q: float) -> tuple[float, np.ndarray]:
        res = simulate(
            units,
            coupling("equatorial"),
            stop=stop,
            step=step,
            parameters={"torque": {"Q": float(q)}},
            outputs=COLUMNS,
        )
        return res["attitude.wz"][-1], np.array([res[c][-1] for c in COLUMNS[1:]])

    # Against the torque-free run: the spin rate also nutates, torque or not.
    wz_free, H_free = final_state(0.0)
    for i, q in enumerate(charges):
        wz, H = final_state(q)
        # arctan2(|a x b|, a.b) keeps the tiny angles that arccos would round to zero
        angle = np.arctan2(np.linalg.norm(np.cross(H_free, H)), H_free @ H)
        out[i] = (q, wz - wz_free, np.degrees(angle))
    return out


def charge_for_drift(table: np.ndarray, drift_deg: float = 1.0) -> float:
    """C: the charge that drifts the spin axis by drift_deg per orbit, from the sweep's
    linear regime (the effect is proportional to Q while it is small)."""
    small = table[(table["drift_deg"] > 0) & (table["drift_deg"] < 0.1)]
    return float(np.median(small["Q"] * drift_deg / small["drift_deg"]))


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--plot", help="PNG to write (log-log)")
    args = ap.parse_args()
    table = sweep_charge()
    print(f"{'Q [C]':>8s} {'delta wz [rad/s]':>17s} {'H drift [deg/orbit]':>20s}")
    for row in table:
        print(f"{row['Q']:8.0e} {row['delta_wz']:17.3e} {row['drift_deg']:20.3e}")
    print(f"a 1 deg/orbit drift of the spin axis takes Q = {charge_for_drift(table):.2f} C")
    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(6, 4))
        ax.loglog(table["Q"], table["drift_deg"], "o-", label="spin-axis drift [deg/orbit]")
        ax.loglog(table["Q"], np.abs(table["delta_wz"]), "s-", label="|spin-rate change| [rad/s]")
        ax.axvspan(1e-7, 1e-6, color="0.85", label="realistic charge")
        ax.set_xlabel("charge Q [C]")
        ax.grid(alpha=0.3, which="both")
        ax.legend()
        fig.tight_layout()
        fig.savefig(args.plot, dpi=110)
