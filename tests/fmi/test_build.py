"""`lorentz-fmu build` from the command line, and what it writes."""

import subprocess
import sys
import zipfile
from pathlib import Path

import fmpy
import pytest
from lxml import etree

ROOT = Path(__file__).resolve().parents[2]
SCHEMA = Path(fmpy.__file__).parent / "schema" / "fmi2" / "fmi2ModelDescription.xsd"


def test_cli_build_writes_every_unit(tmp_path):
    proc = subprocess.run(
        [sys.executable, "-m", "lorentz_fmu.cli", "build", "--out", str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    names = sorted(p.name for p in tmp_path.iterdir())
    units = ["ChargeController.fmu", "EnvironmentTorques.fmu", "LorentzTorque.fmu", "RigidBodyAttitude.fmu"]
    assert names == sorted(["ChargedSpacecraft.ssp", "ChargedSpacecraftEnvironment.ssp", *units])


@pytest.mark.parametrize("name", ["LorentzTorque", "RigidBodyAttitude", "EnvironmentTorques"])
def test_model_description_validates_against_the_fmi2_schema(fmu_dir, name):
    schema = etree.XMLSchema(etree.parse(str(SCHEMA)))
    with zipfile.ZipFile(fmu_dir / f"{name}.fmu") as z:
        doc = etree.fromstring(z.read("modelDescription.xml"))
        names = z.namelist()
    assert schema.validate(doc), schema.error_log
    assert f"binaries/linux64/{name}.so" in names
    assert "resources/lorentz_fmu/physics/torque.py" in names  # the physics ships inside


def test_git_keeps_only_gitkeep_in_build():
    proc = subprocess.run(["git", "ls-files", "build"], cwd=ROOT, capture_output=True, text=True)
    if proc.returncode != 0:
        pytest.skip("not a git checkout")
    assert proc.stdout.split() == ["build/.gitkeep"]


@pytest.mark.parametrize("name", ["LorentzTorque", "RigidBodyAttitude", "EnvironmentTorques"])
def test_the_fmu_bundles_only_the_runtime_layers(fmu_dir, name):
    # resources/ holds pythonfmu, the entry module and lorentz_fmu's physics/ and fmi/: no
    # driver, CLI, plotting or verification code (they need host libraries, and editing them
    # must not make the FMUs stale).
    with zipfile.ZipFile(fmu_dir / f"{name}.fmu") as z:
        bundled = {n.split("/", 2)[2] for n in z.namelist() if n.startswith("resources/lorentz_fmu/")}
        version = etree.fromstring(z.read("modelDescription.xml")).get("version")
    top = {n.split("/")[0] for n in bundled}
    assert top == {"__init__.py", "physics", "fmi"}, top
    assert "physics/torque_unit.py" in bundled and "fmi/guard.py" in bundled
    import lorentz_fmu

    assert version == lorentz_fmu.__version__


def test_editing_the_driver_does_not_make_the_units_stale(tmp_path, monkeypatch):
    import shutil

    from lorentz_fmu import build

    copy = tmp_path / "lorentz_fmu"
    shutil.copytree(build.PACKAGE_DIR, copy, ignore=shutil.ignore_patterns("__pycache__"))
    monkeypatch.setattr(build, "PACKAGE_DIR", copy)
    before = build.source_digest()
    for host_side in ("cli.py", "api.py", "cosim/master.py", "plot.py"):
        (copy / host_side).write_text((copy / host_side).read_text() + "\n# edited\n")
    assert build.source_digest() == before
    (copy / "physics" / "torque.py").write_text((copy / "physics" / "torque.py").read_text() + "\n# edited\n")
    assert build.source_digest() != before
