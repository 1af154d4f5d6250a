"""Shared fixtures: the FMUs are built once per test session, from the checkout's sources,
into a temporary folder (so the suite never depends on a stale build/)."""

from pathlib import Path

import pytest
from c_hosting import HOST_SOURCE, compile_c
from lorentz_fmu.build import build_all


@pytest.fixture(scope="session")
def fmu_dir(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("fmus")
    build_all(out)
    return out


@pytest.fixture(scope="session")
def torque_fmu(fmu_dir) -> Path:
    return fmu_dir / "LorentzTorque.fmu"


@pytest.fixture(scope="session")
def attitude_fmu(fmu_dir) -> Path:
    return fmu_dir / "RigidBodyAttitude.fmu"


@pytest.fixture(scope="session")
def examples():
    """The examples/ scripts as modules (each example is a function a test calls)."""
    import importlib
    import sys
    from types import SimpleNamespace

    root = Path(__file__).resolve().parents[1] / "examples"
    sys.path.insert(0, str(root))
    try:
        names = [
            "convergence",
            "charge_sweep",
            "torque_models",
            "reference_spinner",
            "fmpy_torque",
            "charge_control",
        ]
        return SimpleNamespace(**{n: importlib.import_module(n) for n in names})
    finally:
        sys.path.remove(str(root))


@pytest.fixture(scope="session")
def c_host(tmp_path_factory) -> Path:
    """The plain C FMI host of tests/interop/host/host.c, compiled once."""
    return compile_c(HOST_SOURCE, tmp_path_factory.mktemp("host") / "host")
