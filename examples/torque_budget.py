"""The torque budget of the reference satellite (issue 13; docs/torque_budget.md): the
electric (Lorentz) torque beside gravity gradient, the residual dipole, eddy currents,
aerodynamic drag and solar radiation pressure.

Three studies, all co-simulations of the FMUs (attitude, LorentzTorque, EnvironmentTorques):

- :func:`orbit_budget`: one orbit from EPOCH with every torque acting (the Lorentz torque of
  the report's model at Q = 1e-6 C on MX, EnvironmentTorques' sum on MX2); a second
  LorentzTorque unit with the charge-moment model only observes (its outputs go nowhere). The
  peak and the mean |M| of each torque.
- :func:`equal_charges`: the charge at which each electric model's mean |M| equals each other
  torque's (both models are linear in Q).
- :func:`secular_effects`: each torque alone for a day: the spin axis's drift (the angle of
  H(t) from H(0) [deg]; torque-free, H is conserved) and the spin-rate change Δ|H| / Iz.

    python examples/torque_budget.py [--native] [--day 86400] [--plot-dir docs]
"""

from __future__ import annotations

import argparse
from collections.abc import Mapping
from pathlib import Path

import numpy as np
from lorentz_fmu.build import ensure_built
from lorentz_fmu.cosim import STATE_OUTPUTS, Connection, coupling, simulate
from lorentz_fmu.physics.environment_unit import SWITCHES, TORQUES
from lorentz_fmu.physics.epoch import jd_from_iso
from lorentz_fmu.physics.reference import ENVIRONMENT, PERIOD

EPOCH = "2026-12-13T00:00:00Z"
SKY = {"field_model": 2, "nmax": 13}  # IGRF-14 to degree 13 at EPOCH; Kepler orbit
CHARGE = 1e-6  # C, a realistic charge (MODEL.md "Sizes")
NAMES = {  # EnvironmentTorques' output prefix -> the torque's name
    "gg": "gravity gradient",
    "mag": "residual dipole",
    "eddy": "eddy currents",
    "aero": "aerodynamic",
    "srp": "solar pressure",
}
LORENTZ = {1: "electric, report's model", 2: "electric, charge-moment model"}
SWITCH_OF = dict(zip(TORQUES, SWITCHES, strict=True))


def unit_paths(build_dir: str | Path = "build", native: bool = False) -> dict[str, Path]:
    """Model identifier -> FMU: the native attitude and torque units with ``native`` (built into
    build_dir/native), the native EnvironmentTorques where that build has one, else pythonfmu."""
    build_dir = Path(build_dir)
    ensure_built(build_dir)
    paths = {m: build_dir / f"{m}.fmu" for m in ("RigidBodyAttitude", "LorentzTorque", "EnvironmentTorques")}
    if native:
        from lorentz_fmu.native_build import build_native, native_is_current

        out = build_dir / "native"
        if not native_is_current(out):
            build_native(out)
        paths.update({m: out / f"{m}.fmu" for m in paths if (out / f"{m}.fmu").is_file()})
    return paths


def _sky() -> dict[str, float | int]:
    return {"jd0": jd_from_iso(EPOCH), **SKY}


def _magnitude(res: np.ndarray, prefix: str) -> np.ndarray:
    return np.sqrt(sum(res[f"{prefix}{c}"] ** 2 for c in "XYZ"))


def orbit_budget(
    stop: float = PERIOD,
    step: float = 0.5,
    build_dir: str | Path = "build",
    native: bool = False,
    charge: float = CHARGE,
) -> dict[str, dict]:
    """Every torque over ``stop`` [s] of the coupled run at ``step`` [s] (predictor-corrector),
    the electric ones at ``charge`` [C].

    Returns {"time": [s], "magnitude": name -> |M|(t) [N.m], "peak": name -> [N.m],
    "mean": name -> [N.m], "B": |B|(t) [T], "w": |W|(t) [rad/s]}, names NAMES' and
    LORENTZ's values."""
    fmu = unit_paths(build_dir, native)
    units = {
        "attitude": fmu["RigidBodyAttitude"],
        "torque": fmu["LorentzTorque"],
        "environment": fmu["EnvironmentTorques"],
        "torque2": fmu["LorentzTorque"],
    }
    links = coupling(environment="environment")
    links += [Connection(f"attitude.{v}", f"torque2.{v}") for v in STATE_OUTPUTS]  # it only observes
    sky = _sky()
    parameters = {
        "torque": {**sky, "Q": charge, "torque_model": 1},
        "torque2": {**sky, "Q": charge, "torque_model": 2},
        "environment": sky,
    }
    outputs = [f"environment.M{k}{c}" for k in TORQUES for c in "XYZ"]
    outputs += [f"{u}.M{c}" for u in ("torque", "torque2") for c in "XYZ"] + ["torque.B"]
    outputs += [f"attitude.w{c}" for c in "xyz"]
    res = simulate(
        units,
        links,
        stop=stop,
        step=step,
        parameters=parameters,
        outputs=outputs,
        scheme="predictor-corrector",
        engine="auto",  # the C loop when every unit is native
    )
    magnitude = {NAMES[k]: _magnitude(res, f"environment.M{k}") for k in TORQUES}
    magnitude[LORENTZ[1]] = _magnitude(res, "torque.M")
    magnitude[LORENTZ[2]] = _magnitude(res, "torque2.M")
    return {
        "time": res["time"],
        "magnitude": magnitude,
        "peak": {n: float(m.max()) for n, m in magnitude.items()},
        "mean": {n: float(m.mean()) for n, m in magnitude.items()},
        "B": res["torque.B"],
        "w": np.sqrt(sum(res[f"attitude.w{c}"] ** 2 for c in "xyz")),
    }


def equal_charges(budget: Mapping[str, dict], charge: float = CHARGE) -> dict[str, dict[str, float]]:
    """electric model -> other torque -> the charge [C] at which the model's mean |M| equals
    the other's (the torque is linear in Q: Q* = charge x mean_other / mean_electric)."""
    mean = budget["mean"]
    return {
        lorentz: {other: charge * mean[other] / mean[lorentz] for other in NAMES.values()}
        for lorentz in LORENTZ.values()
    }


def _drift(res: np.ndarray, Iz: float) -> tuple[np.ndarray, np.ndarray]:
    """(the angle [deg] of H(t) from H(0), Δ|H|(t) / Iz [rad/s])."""
    H = np.column_stack([res[f"attitude.H{c}"] for c in "XYZ"])
    # arctan2(|a x b|, a.b) keeps the tiny angles that arccos would round to zero
    angle = np.arctan2(np.linalg.norm(np.cross(H[0], H), axis=1), H @ H[0])
    norm = np.linalg.norm(H, axis=1)
    return np.degrees(angle), (norm - norm[0]) / Iz


def _trapezoid(y: np.ndarray, t: np.ndarray) -> float:
    """∫ y dt [y.s] by the trapezoid rule: the predictor-corrector ramps each input linearly."""
    return float(0.5 * np.sum((y[1:] + y[:-1]) * np.diff(t)))


def secular_effects(
    stop: float = 86400.0,
    step: float = 5.0,
    build_dir: str | Path = "build",
    native: bool = False,
    torques: tuple[str, ...] | None = None,
    scheme: str = "predictor-corrector",
) -> dict[str, dict]:
    """Each torque alone over ``stop`` [s] at ``step`` [s]: name -> {"time" [s], "drift_deg"
    [deg], "spin_rate_change" Δ|H|/Iz [rad/s] (series), "final_drift_deg",
    "final_spin_rate_change", "dH" (H_N(stop) - H_N(0) [N.m.s]) and "impulse" (the trapezoid
    integral of the torque the source delivered, in N [N.m.s]: Euler's law dH_N/dt = M_N
    makes the two equal up to the coupling error)}.

    ``torques`` picks some of NAMES' and LORENTZ's values and "none" (the attitude unit
    alone, the numerical floor); default all. The environment torques run with only their own
    switch on, the electric ones with LorentzTorque alone at Q = CHARGE."""
    fmu = unit_paths(build_dir, native)
    sky = _sky()
    outputs = [f"attitude.H{c}" for c in "XYZ"]
    # name -> (units, connections, parameters, the source's torque in N)
    cases: dict[str, tuple[dict, list[Connection], dict, str]] = {}
    for k in TORQUES:
        switches = {s: s == SWITCH_OF[k] for s in SWITCHES}
        units = {"attitude": fmu["RigidBodyAttitude"], "environment": fmu["EnvironmentTorques"]}
        links = coupling(torque=None, environment="environment")
        cases[NAMES[k]] = (units, links, {"environment": {**sky, **switches}}, "environment.M")
    for model, name in LORENTZ.items():
        units = {"attitude": fmu["RigidBodyAttitude"], "torque": fmu["LorentzTorque"]}
        cases[name] = (units, coupling(), {"torque": {**sky, "Q": CHARGE, "torque_model": model}}, "torque.M")
    # the torque-free floor: the pair at Q = 0 (H is conserved; what remains is round-off)
    units = {"attitude": fmu["RigidBodyAttitude"], "torque": fmu["LorentzTorque"]}
    cases["none"] = (units, coupling(), {"torque": {**sky, "Q": 0.0}}, "torque.M")
    out = {}
    for name, (units, links, parameters, source) in cases.items():
        if torques is not None and name not in torques:
            continue
        columns = [*outputs, *(f"{source}{c}" for c in "XYZ")]
        res = simulate(
            units,
            links,
            stop=stop,
            step=step,
            parameters=parameters,
            outputs=columns,
            scheme=scheme,
            engine="auto",
        )
        drift, rate = _drift(res, ENVIRONMENT.Iz)
        t = res["time"]
        out[name] = {
            "dH": np.array([res[f"attitude.H{c}"][-1] - res[f"attitude.H{c}"][0] for c in "XYZ"]),
            "impulse": np.array([_trapezoid(res[f"{source}{c}"], t) for c in "XYZ"]),
            "time": res["time"],
            "drift_deg": drift,
            "spin_rate_change": rate,
            "final_drift_deg": float(drift[-1]),
            "final_spin_rate_change": float(rate[-1]),
        }
    return out


def markdown_tables(
    budget: Mapping[str, dict], charges: Mapping[str, dict], secular: Mapping[str, dict]
) -> str:
    """The three tables of docs/torque_budget.md."""
    lines = ["| torque | peak \\|M\\| [N·m] | mean \\|M\\| [N·m] |", "|---|---|---|"]
    lines += [f"| {n} | {budget['peak'][n]:.3g} | {budget['mean'][n]:.3g} |" for n in budget["peak"]]
    lines += ["", "| torque | Q* (report's model) [C] | Q* (charge-moment model) [C] |", "|---|---|---|"]
    first, second = LORENTZ.values()
    lines += [f"| {n} | {charges[first][n]:.3g} | {charges[second][n]:.3g} |" for n in NAMES.values()]
    lines += [
        "",
        "| torque alone | spin-axis drift [deg] | spin-rate change Δ\\|H\\|/Iz [rad/s] |",
        "|---|---|---|",
    ]
    lines += [
        f"| {n} | {s['final_drift_deg']:.3g} | {s['final_spin_rate_change']:.3g} |"
        for n, s in secular.items()
    ]
    return "\n".join(lines)


def plot_budget(budget: Mapping[str, dict], path: str | Path) -> None:
    """|M| of every torque over the orbit (log scale; a 30 s running maximum, the spin
    modulates some at twice 3.56 rad/s)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = budget["time"]
    width = max(1, round(30.0 / (t[1] - t[0])))
    fig, ax = plt.subplots(figsize=(9, 5))
    for name, m in budget["magnitude"].items():
        n = len(m) // width * width
        envelope = m[:n].reshape(-1, width).max(axis=1)
        ax.semilogy(t[:n:width] / 60.0, envelope, lw=1.0, label=name)
    ax.set_xlabel(f"minutes after {EPOCH}")
    ax.set_ylabel("|M| [N·m], 30 s maximum")
    ax.set_title(f"Reference drum, one orbit, IGRF-14, Q = {CHARGE:g} C")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)


def plot_secular(secular: Mapping[str, dict], path: str | Path) -> None:
    """The spin axis's drift and the spin-rate change (a 10-minute running mean) of each torque
    alone over the day."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 1, figsize=(9, 8), sharex=True)
    for name, s in secular.items():
        hours = s["time"] / 3600.0
        axes[0].semilogy(hours[1:], np.maximum(s["drift_deg"][1:], 1e-12), lw=0.9, label=name)
        # a 10-minute running mean: gravity gradient's (Ix - Iy) part swings |H| at twice the spin
        width = max(1, min(len(hours), round(600.0 / (s["time"][1] - s["time"][0]))))
        mean = np.convolve(s["spin_rate_change"], np.ones(width) / width, mode="valid")
        axes[1].plot(hours[width - 1 :], mean, lw=0.9, label=name)
    axes[0].set_ylabel("spin-axis drift [deg]")
    axes[1].set_ylabel("Δ|H| / Iz [rad/s], 10-min mean")
    axes[1].set_xlabel(f"hours after {EPOCH}")
    axes[1].set_yscale("symlog", linthresh=1e-9)
    axes[0].set_title("Each torque alone, reference drum (wz = 3.56 rad/s)")
    axes[0].legend(fontsize=8, loc="lower right")
    for ax in axes:
        ax.grid(alpha=0.3, which="both")
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument(
        "--native", action="store_true", help="native attitude and torque units (and environment if built)"
    )
    p.add_argument("--day", type=float, default=86400.0, help="horizon of the secular runs [s]")
    p.add_argument("--step", type=float, default=1.0, help="communication step of the secular runs [s]")
    p.add_argument("--plot-dir", default=None, help="write torque_budget.png and torque_budget_day.png here")
    p.add_argument("--build-dir", default="build")
    args = p.parse_args(argv)
    budget = orbit_budget(build_dir=args.build_dir, native=args.native)
    charges = equal_charges(budget)
    secular = secular_effects(args.day, args.step, build_dir=args.build_dir, native=args.native)
    print(markdown_tables(budget, charges, secular))
    if args.plot_dir:
        Path(args.plot_dir).mkdir(parents=True, exist_ok=True)
        plot_budget(budget, Path(args.plot_dir) / "torque_budget.png")
        plot_secular(secular, Path(args.plot_dir) / "torque_budget_day.png")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
