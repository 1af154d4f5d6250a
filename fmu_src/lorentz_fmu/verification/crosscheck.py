"""FMI cross-check folders for both FMUs (the layout of the Modelica Association's
fmi-cross-check repository), with references computed from the physics modules and the
monolithic integrator, not by the FMUs:

    <out>/fmus/2.0/cs/linux64/lorentz-fmu/<version>/<Model>/
        <Model>.fmu  <Model>_ref.csv  <Model>_in.csv  <Model>_ref.opt  ReadMe.txt

``python -m fmpy.cross_check --fmus_dir <out> --simulate`` then simulates each FMU with
its options and inputs and validates the result against the reference.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
from fmpy import read_model_description

from .. import __version__
from ..cosim.instance import FmuInstance
from ..physics.attitude import STATE_NAMES, dcm
from ..physics.reference import TorqueParameters
from ..physics.torque_unit import OUTPUTS as TORQUE_UNIT_OUTPUTS
from ..physics.torque_unit import TorqueUnitModel
from .monolithic import ATTITUDE_DEFAULTS, STATE, simulate_monolithic

TORQUE_OUTPUTS = TORQUE_UNIT_OUTPUTS
ATTITUDE_OUTPUTS = (*STATE, "HX", "HY", "HZ", "T_rot")
TORQUE_INPUTS = STATE_NAMES  # the attitude state feeds the torque unit
ATTITUDE_TORQUE_N = (2e-3, -1e-3, 5e-4)  # N.m, the attitude unit's constant input torque in N


def _write_csv(path: Path, names: tuple[str, ...] | list[str], columns: list[np.ndarray]) -> None:
    header = ",".join(f'"{n}"' for n in names)
    np.savetxt(path, np.column_stack(columns), delimiter=",", header=header, comments="", fmt="%.17g")


def _opt(path: Path, step: float, stop: float) -> None:
    path.write_text(f"StepSize,{step!r}\nStartTime,0.0\nStopTime,{stop!r}\nRelTol,1e-06\n")


def _torque_case(folder: Path, step: float = 1.0, stop: float = 600.0) -> None:
    """A body turning slowly about an axis tilted from Z, spinning at 3 rad/s, Q = 1e-6 C
    (the FMU default); the reference is the torque of the physics modules at each time."""
    t = np.arange(0.0, stop + step / 2, step)
    angle = 0.01 * t  # rad
    axis = np.array([0.3, -0.2, 0.93])
    axis /= np.linalg.norm(axis)
    q = np.column_stack(
        [
            axis[0] * np.sin(angle / 2),
            axis[1] * np.sin(angle / 2),
            axis[2] * np.sin(angle / 2),
            np.cos(angle / 2),
        ]
    )
    w = np.column_stack([0.02 * np.cos(0.05 * t), 0.02 * np.sin(0.05 * t), 3.0 + 0 * t])
    # Q_in at its start value: with charge_from_input false (the default) the torque is Q's
    _write_csv(folder / "LorentzTorque_in.csv", ("time", *TORQUE_INPUTS, "Q_in"), [t, *q.T, *w.T, 0 * t])
    model = TorqueUnitModel(TorqueParameters())  # the FMU's defaults
    rows = np.array(
        [list(model.outputs(tk, tuple(qk), tuple(wk)).values()) for tk, qk, wk in zip(t, q, w, strict=True)]
    )
    _write_csv(folder / "LorentzTorque_ref.csv", ("time", *TORQUE_OUTPUTS), [t, *rows.T])
    _opt(folder / "LorentzTorque_ref.opt", step, stop)


def _attitude_case(folder: Path, step: float = 0.5, stop: float = 100.0) -> None:
    """The reference spinner under a constant torque given in N; the reference is the
    monolithic scipy DOP853 integration of (5), (6) at rtol 1e-12."""
    t = np.arange(0.0, stop + step / 2, step)
    M_N = np.array(ATTITUDE_TORQUE_N)
    # every input of the unit: the constant N-frame torque, the rest zero
    md = read_model_description(str(folder / "RigidBodyAttitude.fmu"))
    inputs = [v.name for v in md.modelVariables if v.causality == "input"]
    held = dict(zip(("MX", "MY", "MZ"), M_N, strict=True))
    _write_csv(
        folder / "RigidBodyAttitude_in.csv",
        ("time", *inputs),
        [np.array([0.0, stop]), *[np.full(2, held.get(n, 0.0)) for n in inputs]],
    )
    ref = simulate_monolithic(t, torque=lambda tk, q, w: tuple(np.array(dcm(q)) @ M_N))
    inertia = np.array([ATTITUDE_DEFAULTS[n] for n in ("Ix", "Iy", "Iz")])
    q = np.column_stack([ref[f"attitude.{n}"] for n in STATE[:4]])
    w = np.column_stack([ref[f"attitude.{n}"] for n in STATE[4:]])
    H = np.array([np.array(dcm(tuple(qk))).T @ (inertia * wk) for qk, wk in zip(q, w, strict=True)])
    T = 0.5 * (inertia * w**2).sum(axis=1)
    _write_csv(
        folder / "RigidBodyAttitude_ref.csv", ("time", *ATTITUDE_OUTPUTS), [ref["time"], *q.T, *w.T, *H.T, T]
    )
    _opt(folder / "RigidBodyAttitude_ref.opt", step, stop)


README = """{model} {version}, exported by lorentz-fmu (pythonfmu 0.7.0) for FMI 2.0 co-simulation, linux64.

The reference result {model}_ref.csv was computed without the FMU: {how}
The FMU needs a Python 3 interpreter in the importing process (pythonfmu); a non-Python
host preloads libpython (see `lorentz-fmu host-env`).
"""
HOW = {
    "LorentzTorque": "the torque, field and position of the lorentz_fmu physics modules "
    "evaluated at each time for the inputs in LorentzTorque_in.csv.",
    "RigidBodyAttitude": "scipy's DOP853 integration (rtol 1e-12) of Euler's equations and the "
    "quaternion kinematics under the constant N-frame torque of RigidBodyAttitude_in.csv.",
}


def write_cross_check(fmu_dir: str | Path, out: str | Path) -> list[Path]:
    """Write both cross-check folders under out; returns them."""
    out = Path(out)
    folders = []
    for model, case in (("LorentzTorque", _torque_case), ("RigidBodyAttitude", _attitude_case)):
        folder = out / "fmus" / "2.0" / "cs" / "linux64" / "lorentz-fmu" / __version__ / model
        folder.mkdir(parents=True, exist_ok=True)
        shutil.copy2(Path(fmu_dir) / f"{model}.fmu", folder / f"{model}.fmu")
        FmuInstance(folder / f"{model}.fmu", "check").close()  # it loads, before anyone relies on it
        case(folder)
        (folder / "ReadMe.txt").write_text(README.format(model=model, version=__version__, how=HOW[model]))
        folders.append(folder)
    return folders
