"""FMI cross-check folders, checked by fmpy's own cross-check tool; and each FMU run by
fmpy alone, from its command line and from simulate_fmu with inputs from a CSV."""

import re
import subprocess
import sys

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.util import read_csv
from lorentz_fmu.verification.crosscheck import write_cross_check


@pytest.fixture(scope="module")
def cross_check_dir(fmu_dir, tmp_path_factory):
    out = tmp_path_factory.mktemp("xc")
    write_cross_check(fmu_dir, out)
    return out


def test_fmpy_cross_check_passes_both_models(cross_check_dir):
    report = cross_check_dir / "report.html"
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "fmpy.cross_check",
            "--fmus_dir",
            str(cross_check_dir),
            "--simulate",
            "--report",
            str(report),
        ],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    rows = re.findall(r"<tr><td>(.*?)</tr>", report.read_text(), re.S)
    assert sorted(row.split("<")[0].rsplit("/", 1)[-1] for row in rows) == [
        "LorentzTorque",
        "RigidBodyAttitude",
    ]
    for row in rows:
        labels = re.findall(r"label-(\w+)", row)
        # FMU, options, input, reference, (documentation n/a), simulation, result: all good
        assert labels == ["success"] * 4 + ["default", "success", "success"], (row[:200], labels)
        assert "100 %" in row


def test_layout_of_the_cross_check_folders(cross_check_dir):
    for model in ("LorentzTorque", "RigidBodyAttitude"):
        folder = cross_check_dir / "fmus" / "2.0" / "cs" / "linux64" / "lorentz-fmu" / "0.1.0" / model
        names = {p.name for p in folder.iterdir()}
        assert names == {
            f"{model}.fmu",
            f"{model}_ref.csv",
            f"{model}_in.csv",
            f"{model}_ref.opt",
            "ReadMe.txt",
        }


def test_fmpy_command_line_simulates_each_fmu(fmu_dir, tmp_path):
    for model in ("LorentzTorque", "RigidBodyAttitude"):
        out = tmp_path / f"{model}.csv"
        proc = subprocess.run(
            [
                sys.executable,
                "-m",
                "fmpy.cli",
                "simulate",
                str(fmu_dir / f"{model}.fmu"),
                "--stop-time",
                "10",
                "--output-interval",
                "0.5",
                "--output-file",
                str(out),
            ],
            capture_output=True,
            text=True,
            timeout=300,
        )
        assert proc.returncode == 0, proc.stderr[-2000:]
        result = read_csv(str(out))
        assert result["time"][-1] == 10.0 and len(result) == 21


def test_simulate_fmu_with_inputs_from_a_csv(cross_check_dir):
    folder = cross_check_dir / "fmus" / "2.0" / "cs" / "linux64" / "lorentz-fmu" / "0.1.0" / "LorentzTorque"
    inputs = read_csv(str(folder / "LorentzTorque_in.csv"))
    res = simulate_fmu(
        str(folder / "LorentzTorque.fmu"),
        stop_time=600.0,
        output_interval=1.0,
        input=inputs,
        output=["Mz", "X"],
    )
    ref = read_csv(str(folder / "LorentzTorque_ref.csv"))
    # the orbit needs no input: it matches the reference exactly; the torque lags the input one step
    assert np.allclose(res["X"], ref["X"], rtol=1e-12, atol=1e-6)
    assert np.corrcoef(res["Mz"][1:], ref["Mz"][:-1])[0, 1] > 0.999
