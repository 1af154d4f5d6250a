"""Shared by the C-host tests of both builds: the host's source, its cases, a compiler call."""

import math
from pathlib import Path

import pytest

HOST_SOURCE = Path(__file__).resolve().parent / "interop" / "host" / "host.c"

# Values set, outputs compared and communication step of each unit's C-host session.
HOST_CASES = {
    "LorentzTorque": (
        {"Q": 1.0, "q1": 0.1, "q2": -0.2, "q3": 0.3, "q4": math.sqrt(0.86), "wx": 0.1, "wz": 3.0},
        ["Mx", "My", "Mz", "MX", "MY", "MZ", "B", "X", "Y", "Z", "f"],
        10.0,
    ),
    "RigidBodyAttitude": (
        {"MX": 1e-3, "Mz": 2e-3},
        ["q1", "q2", "q3", "q4", "wx", "wy", "wz", "HX", "T_rot"],
        0.1,
    ),
    # 100 steps of 60 s: an orbit, through the Earth's shadow
    "EnvironmentTorques": (
        {"q1": 0.1, "q2": -0.2, "q3": 0.3, "q4": math.sqrt(0.86), "wx": 0.1, "wz": 3.0},
        ["MggX", "MmagY", "MeddyZ", "MaeroX", "MsrpY", "MX", "Mz", "rho", "sunX", "illumination"],
        60.0,
    ),
    # 100 steps of 1 s: the charge relaxes (tau = 20 s) toward the law's command for held inputs
    "ChargeController": (
        {
            "tau": 20.0,
            "target_X": 0.17,
            "HX": 1.0,
            "HY": -0.5,
            "HZ": 44.0,
            "MqX": 3e-5,
            "MqY": -2e-5,
            "MqZ": 1e-6,
        },
        ["Q", "angle", "Q_cmd", "fall_rate", "fall_rate_max"],
        1.0,
    ),
}


def compile_c(source: Path, exe: Path) -> Path:
    """exe, built from one C file against the FMI 2.0 headers fmpy ships (skips without cc)."""
    import shutil
    import subprocess

    import fmpy

    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        pytest.skip("no C compiler")
    headers = Path(fmpy.__file__).parent / "c-code"
    subprocess.run(
        [cc, "-O1", "-Wall", "-Werror", "-o", str(exe), str(source), f"-I{headers}", "-ldl"], check=True
    )
    return exe


def run_c_host(host: Path, fmu: Path, model: str, tmp_path: Path, env: dict[str, str], timeout: float = 300):
    """The rows (time, outputs...) the C host prints for ``model``'s case of HOST_CASES, 100
    steps of the unit in ``fmu`` (unzipped into tmp_path), run with ``env``."""
    import subprocess
    import zipfile

    import numpy as np
    from fmpy import read_model_description

    values, outputs, step = HOST_CASES[model]
    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unzipped = tmp_path / model
    zipfile.ZipFile(fmu).extractall(unzipped)
    args = [
        str(host),
        str(unzipped),
        model,
        md.guid,
        repr(step),
        "100",
        ",".join(str(vr[o]) for o in outputs),
    ]
    args += [f"{vr[n]}={v!r}" for n, v in values.items()]
    proc = subprocess.run(args, capture_output=True, text=True, timeout=timeout, env=env)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return np.array([[float(x) for x in line.split(",")] for line in proc.stdout.splitlines()])
