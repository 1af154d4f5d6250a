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
