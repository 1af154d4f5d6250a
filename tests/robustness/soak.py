"""Soak: a short coupled session of both units in many fresh processes; counts abnormal exits.

    python tests/robustness/soak.py --runs 200 [--steps 300] [--jobs 1] [--fmu-dir DIR]

Each run is a new Python process that drives both FMUs as a user would: a coupled
``lorentz_fmu.cosim.simulate`` (the default scheme, which saves and restores every unit's
state each step), then a hand-driven session that sets parameters after initialization,
gets, sets, serializes and frees FMU states, and frees both instances. A run is normal when
the process exits 0 and printed its summary line; anything else (a signal such as SIGABRT
from glibc's heap checks, SIGSEGV, or any other exit code) is abnormal. The script prints
one line per abnormal run and a total, and exits 0 only if every run was normal.
"""

from __future__ import annotations

import argparse
import signal
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

DONE = "soak session done"
STEP = 1.0  # s, communication step of the coupled session
CHILD_TIMEOUT = 300.0  # s, a run that takes longer counts as abnormal (a hang)


def session(fmu_dir: Path, steps: int) -> str:
    """One coupled session in this process; returns the summary line."""
    from fmpy.fmi1 import FMICallException
    from lorentz_fmu.cosim import coupling, simulate
    from lorentz_fmu.cosim.instance import FmuInstance

    torque_fmu, attitude_fmu = fmu_dir / "LorentzTorque.fmu", fmu_dir / "RigidBodyAttitude.fmu"
    rows = simulate(
        {"torque": torque_fmu, "attitude": attitude_fmu},
        coupling(),
        stop=steps * STEP,
        step=STEP,
        parameters={"torque": {"Q": 1e-3}},
    )
    refused = 0
    with FmuInstance(torque_fmu, "torque") as torque, FmuInstance(attitude_fmu, "attitude") as attitude:
        torque.initialize(0.0)
        attitude.initialize(0.0)
        t = 0.0
        for k in range(steps // 10):
            if k % 5 == 0:  # parameters set after initialization (a unit may refuse them)
                for unit, values in ((torque, {"Q": 1e-3 * (1 + k)}), (attitude, {"Ix": 10.0 + k})):
                    try:
                        unit.set(values)
                    except FMICallException:
                        refused += 1
            states = [u.slave.getFMUstate() for u in (torque, attitude)]
            for u in (torque, attitude):
                u.do_step(t, STEP)
            for u, state in zip((torque, attitude), states, strict=True):
                blob = u.slave.serializeFMUstate(state)
                u.slave.setFMUstate(state)  # roll back, then forward again
                u.slave.freeFMUstate(state)
                copy = u.slave.deSerializeFMUstate(blob)
                u.slave.setFMUstate(copy)
                u.slave.freeFMUstate(copy)
                u.do_step(t, STEP)
            t += STEP
    return f"{DONE}: {len(rows)} coupled rows, {refused} parameter sets refused"


def run_one(fmu_dir: Path, steps: int) -> tuple[int, str, str]:
    """One fresh process; returns (exit code, stdout, stderr). A timeout is exit code None."""
    cmd = [sys.executable, str(Path(__file__).resolve()), "--child", str(fmu_dir), "--steps", str(steps)]
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=CHILD_TIMEOUT)
    except subprocess.TimeoutExpired as exc:
        return None, exc.stdout or "", f"no exit after {CHILD_TIMEOUT:g} s"
    return proc.returncode, proc.stdout, proc.stderr


def describe(code: int | None) -> str:
    if code is None:
        return "hang"
    if code < 0:
        try:
            return f"killed by {signal.Signals(-code).name}"
        except ValueError:
            return f"killed by signal {-code}"
    return f"exit code {code}"


def soak(runs: int, steps: int, jobs: int, fmu_dir: Path | None = None, out=sys.stdout) -> int:
    """Run the session in ``runs`` fresh processes; returns the number of abnormal runs."""
    from lorentz_fmu.build import ensure_built

    with tempfile.TemporaryDirectory(prefix="lorentz_fmu_soak_") as tmp:
        if fmu_dir is None:  # FMUs built from this checkout; a given folder is used as it is
            fmu_dir = Path(tmp)
            ensure_built(fmu_dir)
        start = time.perf_counter()
        with ThreadPoolExecutor(max_workers=jobs) as pool:
            results = list(pool.map(lambda _: run_one(fmu_dir, steps), range(runs)))
        elapsed = time.perf_counter() - start
    abnormal = 0
    for i, (code, stdout, stderr) in enumerate(results):
        if code == 0 and DONE in stdout:
            continue
        abnormal += 1
        tail = " | ".join(stderr.strip().splitlines()[-3:])
        print(f"run {i}: {describe(code)}: {tail}", file=out)
    print(f"{runs} runs in {elapsed:.0f} s, {abnormal} abnormal exits", file=out)
    return abnormal


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=200, help="fresh processes")
    ap.add_argument("--steps", type=int, default=300, help="communication steps of the coupled run")
    ap.add_argument("--jobs", type=int, default=1, help="processes at a time")
    ap.add_argument(
        "--fmu-dir", type=Path, help="use the FMUs in DIR as they are (default: build them in a temp folder)"
    )
    ap.add_argument("--child", type=Path, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    for name in ("runs", "steps", "jobs"):
        if getattr(args, name) < 1:
            ap.error(f"--{name} = {getattr(args, name)} must be at least 1")
    if args.child is not None:
        print(session(args.child, args.steps))
        return 0
    return 1 if soak(args.runs, args.steps, args.jobs, args.fmu_dir) else 0


if __name__ == "__main__":
    sys.exit(main())
