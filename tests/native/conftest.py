"""The native FMUs, built once per session from the checkout's C sources into a temporary
folder (the pythonfmu ones come from the session fixture ``fmu_dir`` of tests/conftest.py)."""

import shutil
from pathlib import Path

import pytest


@pytest.fixture(scope="session")
def native_dir(tmp_path_factory) -> Path:
    from lorentz_fmu.native_build import build_native

    if not (shutil.which("cc") or shutil.which("gcc")):
        pytest.skip("no C compiler")
    out = tmp_path_factory.mktemp("native")
    build_native(out)
    return out


@pytest.fixture(scope="session")
def native_torque(native_dir) -> Path:
    return native_dir / "LorentzTorque.fmu"


@pytest.fixture(scope="session")
def native_attitude(native_dir) -> Path:
    return native_dir / "RigidBodyAttitude.fmu"


@pytest.fixture(scope="session")
def native_spacecraft(native_dir) -> Path:
    return native_dir / "ChargedSpacecraft.fmu"


@pytest.fixture(scope="session")
def native_environment(native_dir) -> Path:
    return native_dir / "EnvironmentTorques.fmu"


@pytest.fixture(scope="session")
def environment_fmu(fmu_dir) -> Path:
    """The pythonfmu EnvironmentTorques (the reference implementation of the native one)."""
    return fmu_dir / "EnvironmentTorques.fmu"
