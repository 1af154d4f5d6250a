"""The native builder: its currency check, a missing compiler, the command line, and the
ChargedSpacecraft example scenario."""

import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
import tomllib
from lorentz_fmu import native_build
from lorentz_fmu.cosim import simulate

ROOT = Path(__file__).resolve().parents[2]


def test_currency_check_follows_sources_and_rejects_broken_files(native_dir, tmp_path, monkeypatch):
    out = tmp_path / "copy"
    shutil.copytree(native_dir, out)
    assert native_build.native_is_current(out)
    # a changed C source makes every FMU stale
    native = tmp_path / "native"
    shutil.copytree(native_build.NATIVE_DIR, native)
    (native / "physics.c").write_text((native / "physics.c").read_text() + "\n/* changed */\n")
    monkeypatch.setattr(native_build, "NATIVE_DIR", native)
    assert not native_build.native_is_current(out)
    monkeypatch.undo()
    # a half-written FMU is not current
    fmu = out / "RigidBodyAttitude.fmu"
    fmu.write_bytes(fmu.read_bytes()[: fmu.stat().st_size // 2])
    assert not native_build.native_is_current(out)
    (out / "RigidBodyAttitude.fmu").unlink()
    assert not native_build.native_is_current(out)


def test_guid_is_derived_from_the_content(native_dir):
    for name in ("LorentzTorque", "RigidBodyAttitude", "ChargedSpacecraft"):
        xml = zipfile.ZipFile(native_dir / f"{name}.fmu").read("modelDescription.xml").decode()
        assert f'guid="{native_build.guid(name)}"' in xml
    assert native_build.guid("LorentzTorque", "a") != native_build.guid("LorentzTorque", "b")


def test_missing_compiler_gives_one_clear_message(tmp_path):
    env = {"PATH": str(tmp_path), "CC": "no-such-cc"}  # nothing to find
    proc = subprocess.run(
        [sys.executable, "-m", "lorentz_fmu.native_build", "--out", str(tmp_path / "out")],
        capture_output=True,
        text=True,
        env=env,
    )
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "no C compiler found" in lines[0] and "install" in lines[0]
    assert not (tmp_path / "out").exists() or not list((tmp_path / "out").iterdir())


@pytest.mark.slow  # builds all four again; the session fixture builds them through build_native()
def test_command_line_builds_the_four_units(tmp_path):
    proc = subprocess.run(
        [sys.executable, "-m", "lorentz_fmu.native_build", "--out", str(tmp_path)],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 0, proc.stderr
    names = sorted(Path(p).name for p in proc.stdout.split())
    assert names == [
        "ChargeController.fmu",
        "ChargedSpacecraft.fmu",
        "EnvironmentTorques.fmu",
        "LorentzTorque.fmu",
        "RigidBodyAttitude.fmu",
    ]
    assert native_build.native_is_current(tmp_path)


def test_charged_spacecraft_example_is_the_reference_scenario_as_one_unit(native_spacecraft):
    doc = tomllib.loads((ROOT / "examples" / "charged_spacecraft.toml").read_text())
    pair = tomllib.loads((ROOT / "examples" / "reference_spinner.toml").read_text())
    params = doc["units"]["spacecraft"]["parameters"]
    assert params == {**pair["units"]["attitude"]["parameters"], **pair["units"]["torque"]["parameters"]}
    sim = doc["simulation"]
    assert sim["step"] == 10.0 and doc["connections"] == []
    wanted = {f"spacecraft.{n}" for n in ("q1", "q2", "q3", "q4", "wx", "wy", "wz")}
    assert wanted <= set(sim["outputs"])
    res = simulate(
        {"spacecraft": native_spacecraft},
        [],
        stop=100.0,
        step=sim["step"],
        parameters={"spacecraft": params},
        outputs=sim["outputs"],
    )
    assert len(res) == 11 and np.isfinite(np.column_stack([res[c] for c in sim["outputs"]])).all()
    # Q = 1e-6 C: a torque of ~1e-11 N.m, whose work over 100 s is far below 1e-9 of the
    # rotational energy (the report's torque does none without the w_g term, MODEL.md reading 4)
    T = res["spacecraft.T_rot"]
    assert np.abs(T / T[0] - 1.0).max() < 1e-9
