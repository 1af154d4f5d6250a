"""A study on the Dask cluster: the spin axis's drift over one orbit against the charge, for
both torque models, and against the orbit's inclination (at Q = 1 C), for the reference
spinner. The same as two `lorentz-fmu sweep` commands (docs/studies.md), through the Python
API so that one figure shows both.

    python examples/charge_study.py [--workers 2] [--out-dir .] [--plot docs/charge_study.png]

Each study's CSV is written as its runs finish, and running the script again resumes them.
The communication step is 1 s (equatorial frame, predictor-corrector): a few percent on the
torque's effect (benchmarks/coupling.py), nothing on a log scale. About 32 runs of one orbit:
a few minutes on two workers.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from lorentz_fmu.study import Study, parse_vary, plan

SCENARIO = Path(__file__).resolve().parent / "reference_spinner.toml"
ORBIT = 5989.0  # s, one orbit of a = 7128.137 km
MODELS = {1: "report (50)-(52)", 2: "charge moment"}  # torque_model -> its name in the figure


def charge_study(
    stop: float = ORBIT,
    step: float = 1.0,
    charges: str = "logspace:-7:1:9",
    inclinations_deg: tuple[float, ...] = (0.0, 15.0, 30.0, 45.0, 60.0, 75.0, 90.0),
    workers: int = 2,
    executor: str = "auto",
    out_dir: str | Path = ".",
    build_dir: str | Path = "build",
) -> tuple[list[dict], list[dict]]:
    """The rows of two studies: drift [deg] against Q [C] (``charges``, a --vary SPEC) for
    both torque models, and against the inclination (``inclinations_deg``) at Q = 1 C;
    ``workers`` and ``executor`` as in :meth:`lorentz_fmu.study.Study.run`."""
    study = Study.from_scenario(SCENARIO, stop_time=stop, step_size=step, build_dir=build_dir)
    models = parse_vary("torque.torque_model=1,2")
    by_charge = plan([models, parse_vary(f"torque.Q={charges}")])
    incs = ",".join(f"{i:g}" for i in inclinations_deg)
    by_inc = plan([models, parse_vary(f"torque.inc={incs} deg")])  # the table holds radians
    out = Path(out_dir)
    rows_q = study.run(by_charge, out / "charge_study_Q.csv", workers=workers, executor=executor)
    at_1C = Study.from_scenario(
        SCENARIO, stop_time=stop, step_size=step, sets=["torque.Q=1"], build_dir=build_dir
    )
    rows_inc = at_1C.run(by_inc, out / "charge_study_inc.csv", workers=workers, executor=executor)
    return rows_q, rows_inc


def plot(rows_q: list[dict], rows_inc: list[dict], path: str | Path) -> Path:
    """Two panels: drift per orbit against Q (log-log) and against the inclination."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4))
    for model, name in MODELS.items():
        q = [r for r in rows_q if r["torque.torque_model"] == model and r["status"] == "ok"]
        a.loglog([r["torque.Q"] for r in q], [r["drift_deg"] for r in q], "o-", label=name)
        inc = [r for r in rows_inc if r["torque.torque_model"] == model and r["status"] == "ok"]
        b.semilogy(
            [math.degrees(r["torque.inc"]) for r in inc], [r["drift_deg"] for r in inc], "o-", label=name
        )
    a.axvspan(1e-7, 1e-6, color="0.85", label="realistic charge")
    a.set_xlabel("charge Q [C]")
    a.set_ylabel("spin-axis drift over one orbit [deg]")
    a.set_title("against the charge (inclination 25°)", fontsize=10)
    b.set_xlabel("orbit inclination [deg]")
    b.set_title("against the inclination (Q = 1 C)", fontsize=10)
    for ax in (a, b):
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle("reference spinner: drift of the spin axis (H in N) over one orbit", fontsize=11)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)


if __name__ == "__main__":  # the guard a LocalCluster's spawned workers need
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out-dir", default=".")
    ap.add_argument("--plot", help="PNG to write")
    args = ap.parse_args()
    rows_q, rows_inc = charge_study(workers=args.workers, out_dir=args.out_dir)
    print(f"{'model':>17s} {'Q [C]':>8s} {'drift [deg/orbit]':>18s}")
    for r in rows_q:
        print(f"{MODELS[r['torque.torque_model']]:>17s} {r['torque.Q']:8.0e} {r['drift_deg']:18.3e}")
    print(f"{'model':>17s} {'inc [deg]':>9s} {'drift [deg/orbit]':>18s}  (Q = 1 C)")
    for r in rows_inc:
        name, inc = MODELS[r["torque.torque_model"]], math.degrees(r["torque.inc"])
        print(f"{name:>17s} {inc:9.1f} {r['drift_deg']:18.3e}")
    if args.plot:
        print(f"wrote {plot(rows_q, rows_inc, args.plot)}")
