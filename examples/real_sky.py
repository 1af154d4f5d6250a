"""What the real sky changes: the reference spinner at an epoch, the report's dipole against
IGRF-14, with and without J2, over one day (issue 12; docs/sky.md).

Four runs of the two units (co-simulation, equatorial frame, step 0.5 s as in charge_sweep.py)
from 2026-12-13T00:00:00Z: the report's tilted dipole, IGRF-14's centred dipole of the epoch,
IGRF-14 to degree 13, and IGRF-14 with J2's secular drift of the orbit. Each records |B| along
the orbit, the torque in N and the angular momentum H, whose direction is the spin axis's
(its drift is the angle from H at t = 0: torque-free, H is conserved). The charge is 1 C, the
size at which charge_sweep.py finds a drift of the order of a degree a day; a realistic charge
(1e-6 C) gives a million times less.

    python examples/real_sky.py [--stop 86400] [--plot docs/real_sky.png]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from lorentz_fmu.build import ensure_built
from lorentz_fmu.cosim import coupling, simulate
from lorentz_fmu.physics.epoch import jd_from_iso

EPOCH = "2026-12-13T00:00:00Z"
CHARGE = 1.0  # C
CASES = {  # run name -> the torque unit's parameters besides jd0 and Q
    "report dipole": {"field_model": 1},
    "IGRF-14 centred dipole": {"field_model": 3},
    "IGRF-14 degree 13": {"field_model": 2, "nmax": 13},
    "IGRF-14 degree 13, J2": {"field_model": 2, "nmax": 13, "orbit_model": 2},
}
COLUMNS = [
    "torque.B",
    *(f"torque.M{c}" for c in "XYZ"),
    *(f"torque.{c}" for c in ("X", "Y", "Z", "VX", "VY", "VZ")),
    *(f"attitude.H{c}" for c in "XYZ"),
]


def run_sky(
    stop: float = 86400.0,
    step: float = 0.5,
    charge: float = CHARGE,
    cases: dict | None = None,
    build_dir: str | Path = "build",
) -> dict[str, np.ndarray]:
    """name -> the run's structured array: time [s], the COLUMNS [T, N.m, m, m/s, N.m.s] and
    drift_deg, the angle [deg] between H(t) and H(0)."""
    ensure_built(build_dir)
    units = {
        "attitude": Path(build_dir) / "RigidBodyAttitude.fmu",
        "torque": Path(build_dir) / "LorentzTorque.fmu",
    }
    jd0 = jd_from_iso(EPOCH)
    out = {}
    for name, params in (cases or CASES).items():
        res = simulate(
            units,
            coupling("equatorial"),
            stop=stop,
            step=step,
            parameters={"torque": {"jd0": jd0, "Q": float(charge), **params}},
            outputs=COLUMNS,
        )
        H = np.column_stack([res[f"attitude.H{c}"] for c in "XYZ"])
        # arctan2(|a x b|, a.b) keeps the tiny angles that arccos would round to zero
        angle = np.arctan2(np.linalg.norm(np.cross(H[0], H), axis=1), H @ H[0])
        table = np.zeros(len(res), dtype=[*res.dtype.descr, ("drift_deg", float)])
        for n in res.dtype.names:
            table[n] = res[n]
        table["drift_deg"] = np.degrees(angle)
        out[name] = table
    return out


def node_deg(res: np.ndarray) -> np.ndarray:
    """deg: the right ascension of the ascending node from r x v in N, unwrapped."""
    r = np.column_stack([res[f"torque.{c}"] for c in "XYZ"])
    v = np.column_stack([res[f"torque.V{c}"] for c in "XYZ"])
    h = np.cross(r, v)
    return np.degrees(np.unwrap(np.arctan2(h[:, 0], -h[:, 1])))


def summary(runs: dict[str, np.ndarray]) -> dict[str, dict[str, float]]:
    """name -> |B| range [uT], the rms of the N-frame torque [N.m], the final spin-axis drift
    [deg], the node's change [deg] and the distance [km] from the first run's final position."""
    first = next(iter(runs.values()))
    r_first = np.array([first[f"torque.{c}"][-1] for c in "XYZ"])
    rows = {}
    for name, res in runs.items():
        M = np.column_stack([res[f"torque.M{c}"] for c in "XYZ"])
        node = node_deg(res)
        r_end = np.array([res[f"torque.{c}"][-1] for c in "XYZ"])
        rows[name] = {
            "B_min_uT": 1e6 * res["torque.B"].min(),
            "B_max_uT": 1e6 * res["torque.B"].max(),
            **{f"M{c}_rms": float(np.sqrt(np.mean(M[:, i] ** 2))) for i, c in enumerate("XYZ")},
            "drift_deg": float(res["drift_deg"][-1]),
            "node_change_deg": float(node[-1] - node[0]),
            "position_gap_km": float(np.linalg.norm(r_end - r_first) / 1e3),
        }
    return rows


def plot_sky(runs: dict[str, np.ndarray], path: str) -> None:
    """Write a figure: |B| along the orbit, the torque's N components (a 10-minute running
    mean: the spin modulates them at 3.56 rad/s), and the spin axis's drift."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(5, 1, figsize=(9, 13), sharex=True)
    for name, res in runs.items():
        dt = res["time"][1] - res["time"][0]
        width = max(1, min(len(res), round(600.0 / dt)))
        kernel = np.ones(width)
        count = np.convolve(np.ones(len(res)), kernel, mode="same")  # fewer samples at the ends
        every = max(1, round(5.0 / dt))  # plot a point per 5 s: the curves are smooth at that scale
        hours = res["time"][::every] / 3600.0
        axes[0].plot(hours, 1e6 * res["torque.B"][::every], lw=0.6, label=name)
        for ax, c in zip(axes[1:4], "XYZ", strict=True):
            mean = np.convolve(res[f"torque.M{c}"], kernel, mode="same") / count
            ax.plot(hours, mean[::every], lw=0.8, label=name)
        axes[4].plot(hours, res["drift_deg"][::every], lw=0.9, label=name)
    axes[0].set_ylabel("|B| [µT]")
    for ax, c in zip(axes[1:4], "XYZ", strict=True):
        ax.set_ylabel(f"M{c} [N·m]\n10-min mean")
    axes[4].set_ylabel("spin axis drift [deg]")
    axes[4].set_xlabel(f"hours after {EPOCH}")
    axes[0].legend(fontsize=8, loc="upper right")
    axes[0].set_title(f"Reference spinner, Q = {CHARGE:g} C: report dipole vs IGRF-14, J2 on/off")
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--stop", type=float, default=86400.0, help="s (default one day)")
    ap.add_argument("--step", type=float, default=0.5, help="communication step [s]")
    ap.add_argument("--plot", help="PNG to write (e.g. docs/real_sky.png)")
    ap.add_argument("--build-dir", default="build")
    ap.add_argument("--save", help="also keep the runs in this .npz (for plotting again)")
    ap.add_argument("--load", help="plot and summarize the runs of a --save file instead of running")
    args = ap.parse_args()
    if args.load:
        with np.load(args.load) as saved:
            runs = {name: saved[name] for name in saved.files}
    else:
        runs = run_sky(args.stop, args.step, build_dir=args.build_dir)
    if args.save:
        np.savez(args.save, **runs)
    for name, row in summary(runs).items():
        print(f"{name:24s} " + "  ".join(f"{k} {v:.4g}" for k, v in row.items()))
    if args.plot:
        plot_sky(runs, args.plot)
