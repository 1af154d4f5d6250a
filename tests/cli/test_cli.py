"""`lorentz-fmu simulate` in a subprocess: files written, messages and exit codes."""

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SCENARIO = ROOT / "examples" / "reference_spinner.toml"


def cli(*args, cwd=None):
    return subprocess.run(
        [sys.executable, "-m", "lorentz_fmu.cli", *map(str, args)],
        capture_output=True,
        text=True,
        timeout=600,
        cwd=cwd,
    )


def test_simulate_writes_csv_and_png(fmu_dir, tmp_path):
    proc = cli(
        "simulate",
        SCENARIO,
        "--stop",
        20,
        "--set",
        "torque.Q=1.0",
        "--out",
        tmp_path / "r.csv",
        "--plot",
        tmp_path / "r.png",
        "--build-dir",
        fmu_dir,
    )
    assert proc.returncode == 0, proc.stderr
    header = (tmp_path / "r.csv").read_text().splitlines()[0]
    assert header.startswith('"time",') and '"attitude.wz"' in header and '"torque.MX"' in header
    assert len((tmp_path / "r.csv").read_text().splitlines()) == 202
    assert (tmp_path / "r.png").stat().st_size > 30_000
    assert "200 steps of 0.1 s" in proc.stdout


def test_simulate_builds_the_units_when_build_lacks_them_or_they_are_stale(tmp_path):
    proc = cli("simulate", SCENARIO, "--stop", 1, "--out", tmp_path / "r.csv", "--build-dir", tmp_path / "b")
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "b" / "LorentzTorque.fmu").is_file() and "built the units" in proc.stderr
    again = cli("simulate", SCENARIO, "--stop", 1, "--out", tmp_path / "r.csv", "--build-dir", tmp_path / "b")
    assert again.returncode == 0 and "built the units" not in again.stderr  # current: kept
    stale = tmp_path / "b" / "LorentzTorque.fmu"
    stale.write_bytes(b"not an FMU")  # stands for one built from other sources
    third = cli("simulate", SCENARIO, "--stop", 1, "--out", tmp_path / "r.csv", "--build-dir", tmp_path / "b")
    assert third.returncode == 0 and "built the units" in third.stderr


def write(tmp_path, text):
    path = tmp_path / "s.toml"
    path.write_text(SCENARIO.read_text() + text)
    return path


@pytest.mark.parametrize(
    ("args", "extra", "message"),
    [
        (["--set", "nounit.Q=1"], "", "unknown unit 'nounit'"),
        (["--set", "torque.nope=1"], "", "unit 'torque' has no variable 'nope'"),
        (["--set", "torque.Q=abc"], "", "'abc' is not a number"),
        (["--set", "torque.wx=1"], "", "torque.wx is an input, not a parameter"),
        (["--step", "-1"], "", "step = -1.0 s must be positive"),
        (["--stop", "0"], "", "stop = 0.0 s must be after start = 0.0 s"),
        ([], "\n[units.torque.parameters.extra]\n", "unit 'torque' has no variable 'extra'"),
        (["--stop", "1"], "\n[connections_bad]\n", "the scenario has no key 'connections_bad'"),
    ],
)
def test_bad_scenario_input_gets_one_message_and_exit_code_2(fmu_dir, tmp_path, args, extra, message):
    scenario = write(tmp_path, extra) if extra else SCENARIO
    proc = cli("simulate", scenario, *args, "--out", tmp_path / "r.csv", "--build-dir", fmu_dir)
    assert proc.returncode == 2, proc.stderr
    errors = [ln for ln in proc.stderr.splitlines() if ln.startswith("lorentz-fmu simulate: error:")]
    assert len(errors) == 1 and message in errors[0], proc.stderr
    assert not (tmp_path / "r.csv").exists()  # nothing ran


@pytest.mark.parametrize(
    ("replace", "message"),
    [
        (("Q = 1e-6 ", 'Q = "abc" '), "torque.Q = 'abc' must be a number"),
        (("torque_model = 1 ", "torque_model = 1.5 "), "torque.torque_model = 1.5 must be an integer"),
        (("step = 0.1 ", 'step = "fast" '), "simulation.step = 'fast' must be a number"),
        (('frame = "equatorial"', 'frame = "polar"'), "simulation.frame = 'polar' must be one of"),
        (('fmu = "LorentzTorque"', 'fmu = "Nope"'), "fmu = 'Nope' is neither"),
    ],
)
def test_bad_values_in_the_file_are_named(fmu_dir, tmp_path, replace, message):
    text = SCENARIO.read_text()
    assert replace[0] in text
    path = tmp_path / "s.toml"
    path.write_text(text.replace(replace[0], replace[1]))
    proc = cli("simulate", path, "--out", tmp_path / "r.csv", "--build-dir", fmu_dir)
    assert proc.returncode == 2 and message in proc.stderr, proc.stderr


def test_missing_scenario_file(tmp_path):
    proc = cli("simulate", tmp_path / "none.toml")
    assert proc.returncode == 2 and "cannot read scenario" in proc.stderr


def test_a_rejected_parameter_fails_the_run_with_the_units_message(fmu_dir, tmp_path):
    proc = cli(
        "simulate", SCENARIO, "--set", "torque.e=1.5", "--out", tmp_path / "r.csv", "--build-dir", fmu_dir
    )
    assert proc.returncode == 1
    assert "torque (LorentzTorque.fmu) failed in initialization" in proc.stderr
    assert "e = 1.5 is out of range" in proc.stderr
    assert (tmp_path / "r.csv").exists()  # the rows so far (none) are saved


def test_progress_bar_appears_only_after_a_second(monkeypatch, capsys):
    from lorentz_fmu import cli as cli_module

    clock = iter([0.0, 0.5, 1.5, 7.0, 7.1])
    monkeypatch.setattr(cli_module.time, "perf_counter", lambda: next(clock))
    bar = cli_module._Progress("run")
    bar(1, 10)  # 0.5 s: nothing yet
    assert capsys.readouterr().err == ""
    bar(2, 10)  # 1.5 s: shown
    bar(10, 10)  # the end is always shown
    err = capsys.readouterr().err
    assert "run [######" in err and "100.0% 10/10 steps" in err


def test_simulate_runs_the_ssp_package_with_an_ssv_override(fmu_dir, tmp_path):
    from lorentz_fmu.fmi.lorentz_torque import VARIABLES
    from lorentz_fmu.ssp import parameter_set, xml_bytes

    (tmp_path / "charged.ssv").write_bytes(xml_bytes(parameter_set("charged", VARIABLES, {"Q": 1.0})))
    ssp = fmu_dir / "ChargedSpacecraft.ssp"
    plain = cli("simulate", ssp, "--stop", 1, "--out", tmp_path / "a.csv")
    charged = cli(
        "simulate",
        ssp,
        "--stop",
        1,
        "--ssv",
        f"torque={tmp_path / 'charged.ssv'}",
        "--out",
        tmp_path / "b.csv",
    )
    assert plain.returncode == 0 and charged.returncode == 0, plain.stderr + charged.stderr
    from fmpy.util import read_csv

    a, b = read_csv(str(tmp_path / "a.csv")), read_csv(str(tmp_path / "b.csv"))
    assert b["torque.MX"][0] / a["torque.MX"][0] == pytest.approx(1e6, rel=1e-9)  # Q: 1e-6 C -> 1 C
    bad = cli("simulate", ssp, "--ssv", f"nobody={tmp_path / 'charged.ssv'}", "--out", tmp_path / "c.csv")
    assert bad.returncode == 2 and "no component 'nobody'" in bad.stderr
