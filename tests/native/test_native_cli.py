"""`lorentz-fmu build --native` and `simulate --native`: the command line runs the same
scenarios with the native units, and its results are the Python units' (to round-off)."""

import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from fmpy.util import read_csv

ROOT = Path(__file__).resolve().parents[2]
SCENARIO = ROOT / "examples" / "reference_spinner.toml"
SAME_TO_ROUND_OFF = 1e-12  # relative: the native units are the same arithmetic in C


def cli(*args, env=None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "lorentz_fmu.cli", *map(str, args)], capture_output=True, text=True, env=env
    )


@pytest.fixture
def build_dir(tmp_path, fmu_dir, native_dir) -> Path:
    """A build folder holding both builds (copied from the session's)."""
    out = tmp_path / "build"
    shutil.copytree(fmu_dir, out)
    shutil.copytree(native_dir, out / "native")
    return out


def test_simulate_native_reproduces_the_python_units(build_dir, tmp_path):
    args = ("simulate", SCENARIO, "--stop", "60", "--set", "torque.Q=1.0", "--build-dir", build_dir)
    py = cli(*args, "--out", tmp_path / "py.csv")
    nat = cli(*args, "--native", "--out", tmp_path / "native.csv")
    assert py.returncode == 0 and nat.returncode == 0, (py.stderr, nat.stderr)
    assert "built" not in nat.stderr  # the copied native build is current: not rebuilt
    a, b = read_csv(tmp_path / "py.csv"), read_csv(tmp_path / "native.csv")
    assert a.dtype.names == b.dtype.names and len(a) == len(b) == 601
    for name in a.dtype.names:
        scale = max(np.abs(a[name]).max(), 1e-300)
        assert np.abs(a[name] - b[name]).max() <= SAME_TO_ROUND_OFF * scale, name


def test_charged_spacecraft_scenario_builds_the_native_units_when_missing(tmp_path, native_dir):
    proc = cli(
        "simulate", ROOT / "examples" / "charged_spacecraft.toml", "--stop", "100",
        "--build-dir", tmp_path / "build", "--out", tmp_path / "cs.csv",
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert "built the native units" in proc.stderr
    res = read_csv(tmp_path / "cs.csv")
    assert res["time"][-1] == 100.0 and np.isfinite(res["spacecraft.q1"]).all()


def test_build_native_without_a_compiler_is_one_message(tmp_path):
    env = {"PATH": str(tmp_path), "CC": "no-such-cc"}
    proc = cli("build", "--native", "--out", tmp_path / "out", env=env)
    assert proc.returncode == 2
    (line,) = proc.stderr.strip().splitlines()
    assert "no C compiler found" in line
