"""Shared fixtures: the FMUs are built once per test session, from the checkout's sources,
into a temporary folder (so the suite never depends on a stale build/)."""

from pathlib import Path

import pytest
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
