"""Charge-modulation attitude control (issue 14): examples/charge_control.toml over ten orbits,
against the uncontrolled run and constant charges of +-Q_max, and the cost of the charging
time constant; the figure and the numbers of docs/charge_control.md.

python examples/charge_control.py [--orbits 10] [--step 0.2] [--plot docs/charge_control.png]

The ten-orbit runs use the native units under the native engine (a C compiler is needed; about
5 s a run); run_case(native=False) runs the pythonfmu build instead.
"""

from __future__ import annotations

import argparse
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from lorentz_fmu.api import run_scenario
from lorentz_fmu.scenario import load

HERE = Path(__file__).resolve().parent
SCENARIO = HERE / "charge_control.toml"
PERIOD = 5989.0  # s, the reference orbit's period
Q_MAX = 1.0  # C, the scenario's
H_COLS = ("attitude.HX", "attitude.HY", "attitude.HZ")
MQ_COLS = ("torque.MqX", "torque.MqY", "torque.MqZ")
COLUMNS = [*H_COLS, *MQ_COLS, "controller.Q", "controller.angle", "torque.MX", "torque.MY", "torque.MZ"]
# The runs of the study: name -> start values on top of the scenario
CASES: dict[str, dict[str, float | bool]] = {
    "controlled": {},
    "uncontrolled": {"torque.charge_from_input": False, "torque.Q": 0.0},
    "+Q_max": {"torque.charge_from_input": False, "torque.Q": Q_MAX},
    "-Q_max": {"torque.charge_from_input": False, "torque.Q": -Q_MAX},
    "tau = 10 s": {"controller.tau": 10.0},
    "tau = 100 s": {"controller.tau": 100.0},
    "width = 0.05": {"controller.width": 0.05},
}


def run_case(
    case: str = "controlled",
    stop: float = 10 * PERIOD,
    step: float = 0.2,
    native: bool = True,
    build_dir: str | Path = "build",
    extra: dict[str, float | bool] | None = None,
) -> np.ndarray:
    """The result array of one run of the study (``case`` a key of CASES), with the columns
    the measurement needs; ``extra`` start values on top."""
    return run_scenario(
        SCENARIO,
        stop_time=stop,
        step_size=step,
        start_values={**CASES[case], **(extra or {})},
        output=COLUMNS,
        native=native,
        build_dir=build_dir,
        engine="auto",
    )


def target() -> np.ndarray:
    """1: the scenario's target direction, normalized (as the controller normalizes it)."""
    p = load(SCENARIO).parameters["controller"]
    t = np.array([p["target_X"], p["target_Y"], p["target_Z"]], float)
    return t / np.linalg.norm(t)


@dataclass
class Measured:
    """What docs/charge_control.md reports of one run (angles in rad, rates in rad/s)."""

    angle: np.ndarray  # rad, between H and the target at every row, from the H columns
    orbit_angles: np.ndarray  # rad, at the start of each orbit and at the end
    fall: float  # rad, the angle's fall over the run
    bound: float  # rad, the integral over the run of Q_max |e.Mq| / |H|: the most any law could fall
    ratio: float  # 1, fall / bound
    max_rise: float  # rad, the largest rise of the angle over one communication step
    max_abs_Q: float  # C, the largest charge the torque was evaluated for, (M.Mq)/|Mq|²
    H_change: float  # 1, the largest relative change of |H|
    travel: float  # C, the controller's charge's total variation over the run (the charging effort)


def measure(result: np.ndarray, period: float = PERIOD, q_max: float = Q_MAX) -> Measured:
    """The run's angle to the target and the bound of MODEL.md, computed here from the recorded
    H and torque per coulomb (independently of the controller's own outputs)."""
    t = result["time"]
    H = np.column_stack([result[c] for c in H_COLS])
    Mq = np.column_stack([result[c] for c in MQ_COLS])
    M = np.column_stack([result[c] for c in ("torque.MX", "torque.MY", "torque.MZ")])
    h = np.linalg.norm(H, axis=1)
    H_hat = H / h[:, None]
    t_hat = target()
    c = H_hat @ t_hat
    angle = np.arctan2(np.linalg.norm(np.cross(H_hat, t_hat), axis=1), c)
    e = t_hat[None, :] - c[:, None] * H_hat
    e /= np.linalg.norm(e, axis=1)[:, None]
    rate_bound = q_max * np.abs(np.sum(e * Mq, axis=1)) / h  # rad/s: dθ/dt = -Q (e.Mq)/|H|
    bound = float(np.trapezoid(rate_bound, t))
    fall = float(angle[0] - angle[-1])
    marks = np.append(np.arange(t[0], t[-1], period), t[-1])
    return Measured(
        angle=angle,
        orbit_angles=np.interp(marks, t, angle),
        fall=fall,
        bound=bound,
        ratio=fall / bound,
        max_rise=float(np.max(np.diff(angle))),
        max_abs_Q=float(np.max(np.abs(np.sum(M * Mq, axis=1) / np.sum(Mq * Mq, axis=1)))),
        H_change=float(np.max(np.abs(h / h[0] - 1.0))),
        travel=float(np.sum(np.abs(np.diff(result["controller.Q"])))),
    )


def plot(results: dict[str, np.ndarray], path: str | Path) -> Path:
    """The study's figure: the angle to the target for every run, and the charge."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(3, 1, figsize=(9, 10))
    for name, res in results.items():
        m = measure(res)
        axes[0].plot(res["time"] / PERIOD, np.degrees(m.angle), lw=1.0, label=name)
    axes[0].set_ylabel("angle of H to the target [deg]")
    axes[0].set_xlabel("time [orbits]")
    axes[0].legend(fontsize="small", ncol=3, loc="lower left")
    for name in ("controlled", "tau = 100 s"):
        res = results[name]
        axes[1].plot(res["time"] / PERIOD, res["controller.Q"], lw=0.6, label=name)
    axes[1].set_ylabel("charge Q [C]")
    axes[1].set_xlabel("time [orbits]")
    axes[1].legend(fontsize="small", loc="lower left")
    # a close look at a sign change of e.Mq, where the law switches
    res = results["controlled"]
    Q = res["controller.Q"]
    flips = np.flatnonzero(np.diff(np.sign(Q)) != 0)
    t0 = res["time"][flips[0]] if len(flips) else res["time"][0]
    for name in ("controlled", "tau = 10 s", "tau = 100 s", "width = 0.05"):
        r = results[name]
        sel = (r["time"] > t0 - 150.0) & (r["time"] < t0 + 450.0)
        axes[2].plot(r["time"][sel], r["controller.Q"][sel], lw=0.8, label=name)
    axes[2].set_ylabel("charge Q [C]")
    axes[2].set_xlabel("time [s] (around the first sign change of the command)")
    axes[2].legend(fontsize="small", loc="lower left")
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.suptitle("Charge-modulation control of the reference spinner, |Q| <= 1 C, target 10° away")
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def study(orbits: int = 10, step: float = 0.2, plot_path: str | Path | None = None) -> dict[str, Measured]:
    """Every run of CASES over ``orbits`` orbits; prints the table of docs/charge_control.md."""
    results, seconds = {}, {}
    for name in CASES:
        start = time.perf_counter()
        results[name] = run_case(name, orbits * PERIOD, step)
        seconds[name] = time.perf_counter() - start
    measured = {name: measure(res) for name, res in results.items()}
    print(f"{orbits} orbits, step {step} s; angles in degrees")
    head = ("run", "start", "end", "fall", "bound", "ratio", "max rise", "max|Q|", "travel", "time")
    print(" ".join(f"{h:>{w}}" for h, w in zip(head, (14, 8, 8, 8, 8, 7, 10, 7, 8, 6), strict=True)))
    for name, m in measured.items():
        print(
            f"{name:>14} {np.degrees(m.angle[0]):8.4f} {np.degrees(m.angle[-1]):8.4f} "
            f"{np.degrees(m.fall):8.4f} {np.degrees(m.bound):8.4f} {m.ratio:7.2%} "
            f"{np.degrees(m.max_rise):10.2e} {m.max_abs_Q:7.4f} {m.travel:8.1f} {seconds[name]:5.1f}s"
        )
    print(
        "controlled, angle at each orbit [deg]:", np.round(np.degrees(measured["controlled"].orbit_angles), 4)
    )
    if plot_path:
        plot(results, plot_path)
    return measured


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--orbits", type=int, default=10)
    ap.add_argument("--step", type=float, default=0.2, help="communication step [s]")
    ap.add_argument("--plot", default=str(HERE.parent / "docs" / "charge_control.png"), help="PNG to write")
    args = ap.parse_args()
    study(args.orbits, args.step, args.plot)
