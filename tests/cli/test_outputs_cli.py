"""`lorentz-fmu simulate --output/--output-interval`, the derived columns of the CSV, and
numbers with units in scenario files and --set (cli.main in this process: one error line,
exit code 2, no traceback)."""

import math
import os
import signal
from pathlib import Path

import numpy as np
import pytest
from fmpy.util import read_csv
from lorentz_fmu import cli
from scipy.spatial.transform import Rotation

ROOT = Path(__file__).resolve().parents[2]
SCENARIO = ROOT / "examples" / "reference_spinner.toml"
DERIVED = ["attitude.spin_ra", "attitude.spin_dec", "attitude.spin_drift", "attitude.spin_rate"]


def run(capsys, *args) -> tuple[int, str]:
    code = cli.main(["simulate", *map(str, args)])
    return code, capsys.readouterr().err


def one_error(err: str) -> str:
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("lorentz-fmu simulate: error: "), err
    return lines[0]


def test_selected_outputs_every_kth_step_with_derived_columns(fmu_dir, tmp_path, capsys):
    out = tmp_path / "r.csv"
    state = [f"attitude.{v}" for v in ("wx", "wy", "wz", "q1", "q2", "q3", "q4", "HX", "HY", "HZ")]
    cols = [*state, "attitude.spin_rate", "attitude.spin_drift"]
    args = ["--stop", 3, "--output-interval", "1 s", "--set", "torque.Q=1", "--build-dir", fmu_dir]
    code, err = run(capsys, SCENARIO, *args, *[a for c in cols for a in ("--output", c)], "--out", out)
    assert code == 0, err
    res = read_csv(str(out))
    assert res.dtype.names == ("time", *cols)
    assert np.array_equal(res["time"], [0.0, 1.0, 2.0, 3.0])
    # the rate about the spin axis W . H/|H|, with H rotated into B by scipy (scalar last; A(q)
    # maps N to B, the inverse of scipy's active rotation), against the code's 2 T/|H|
    column = {c: res[f"attitude.{c}"] for c in ("wx", "wy", "wz", "q1", "q2", "q3", "q4", "HX", "HY", "HZ")}
    q = np.column_stack([column[c] for c in ("q1", "q2", "q3", "q4")])
    H_B = Rotation.from_quat(q).inv().apply(np.column_stack([column[c] for c in ("HX", "HY", "HZ")]))
    W = np.column_stack([column[c] for c in ("wx", "wy", "wz")])
    want = np.sum(W * H_B, axis=1) / np.linalg.norm(H_B, axis=1)
    assert np.max(np.abs(res["attitude.spin_rate"] - want)) < 1e-12  # rad/s (CSV's 17 digits)
    assert res["attitude.spin_drift"][0] == 0.0 and np.all(res["attitude.spin_drift"][1:] > 0.0)


def test_the_default_csv_has_the_files_outputs_and_the_derived_columns(fmu_dir, tmp_path, capsys):
    out = tmp_path / "r.csv"
    code, err = run(capsys, SCENARIO, "--stop", 0.5, "--build-dir", fmu_dir, "--out", out)
    assert code == 0, err
    header = out.read_text().splitlines()[0].replace('"', "").split(",")
    assert (
        header[-4:] == DERIVED and "attitude.HZ" in header and len(out.read_text().splitlines()) == 1 + 6
    )  # header, 5 steps


def test_an_interrupted_decimated_run_writes_its_rows_so_far(fmu_dir, tmp_path, capsys, monkeypatch):
    progress = cli._Progress.__call__

    def interrupt_at_23(self, k, n):
        if k == 23:
            os.kill(os.getpid(), signal.SIGINT)
        progress(self, k, n)

    monkeypatch.setattr(cli._Progress, "__call__", interrupt_at_23)
    out = tmp_path / "r.csv"
    args = ["--stop", 5, "--output-interval", "10 steps", "--output", "attitude.spin_drift"]
    code, err = run(capsys, SCENARIO, *args, "--build-dir", fmu_dir, "--out", out)
    assert code == 128 + signal.SIGINT, err
    res = read_csv(str(out))
    assert np.allclose(res["time"], [0.0, 1.0, 2.0, 2.3], rtol=0.0, atol=1e-12)  # s
    assert "the 4 rows recorded are in" in err


def with_params(tmp_path, **values) -> Path:
    text = SCENARIO.read_text()
    for key, value in values.items():
        lines = [ln for ln in text.splitlines() if ln.startswith(f"{key} = ")]
        assert len(lines) == 1, key
        text = text.replace(lines[0], f"{key} = {value}")
    path = tmp_path / "s.toml"
    path.write_text(text)
    return path


def test_degrees_in_the_file_are_the_radians_they_name(fmu_dir, tmp_path, capsys):
    radians = with_params(
        tmp_path, inc=math.radians(25), raan=math.radians(30), argp=math.radians(40), f0=math.radians(10)
    )
    assert '"25 deg"' in SCENARIO.read_text()  # the example is written in degrees
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    common = ["--stop", 0.5, "--set", "torque.Q=1", "--build-dir", fmu_dir]
    assert run(capsys, SCENARIO, *common, "--out", a)[0] == 0
    assert run(capsys, radians, *common, "--out", b)[0] == 0
    assert a.read_text() == b.read_text()
    # the same through --set, in another unit
    c = tmp_path / "c.csv"
    assert run(capsys, radians, *common, "--set", "torque.a=7128.137 km", "--out", c)[0] == 0
    assert c.read_text() == b.read_text()


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (["--set", "torque.inc=25 m"], ["--set 'torque.inc=25 m'", "'m' is not a unit", "rad, deg"]),
        (["--set", "torque.Q=1 deg"], ["torque.Q=1 deg", "'deg' is not a unit", "units: C"]),
        (["--set", "torque.torque_model=1 deg"], ["torque.torque_model", "must be an integer"]),
        (["--output", "attitude.spin_rte"], ["--output 'attitude.spin_rte'", "did you mean", "spin_rate"]),
        (["--output", "torque.nope"], ["--output 'torque.nope'", "no variable 'nope'", "valid names: "]),
        (["--output", "torque.spin_ra"], ["--output 'torque.spin_ra' needs 'torque.HX'"]),
        (
            ["--output-interval", "0.25"],
            ["--output-interval", "0.25 s", "whole multiple of the step = 0.1 s"],
        ),
        (["--output-interval", "10 m"], ["--output-interval = '10 m'", "s, min, h, d, steps"]),
        (["--output-interval", "0 steps"], ["--output-interval = '0 steps' must be positive"]),
    ],
)
def test_bad_units_and_outputs_are_one_line_naming_them(fmu_dir, tmp_path, capsys, args, words):
    out = tmp_path / "r.csv"
    code, err = run(capsys, SCENARIO, "--stop", 1, *args, "--build-dir", fmu_dir, "--out", out)
    assert code == 2
    line = one_error(err)
    assert all(w in line for w in words), line
    assert not out.exists()


def test_a_wrong_unit_in_the_file_names_file_key_value_and_units(fmu_dir, tmp_path, capsys):
    path = with_params(tmp_path, inc='"25 m"')
    code, err = run(capsys, path, "--stop", 1, "--build-dir", fmu_dir, "--out", tmp_path / "r.csv")
    assert code == 2
    line = one_error(err)
    assert (
        f"{path}: torque.inc = '25 m': 'm' is not a unit of this variable (declared in rad; units: rad, deg)"
        in line
    )


def test_the_files_output_interval_and_its_mistakes(fmu_dir, tmp_path, capsys):
    text = SCENARIO.read_text().replace("step = 0.1 ", 'step = 0.1\noutput_interval = "0.5 s"\n', 1)
    path = tmp_path / "s.toml"
    path.write_text(text)
    out = tmp_path / "r.csv"
    assert run(capsys, path, "--stop", 1, "--build-dir", fmu_dir, "--out", out)[0] == 0
    assert np.allclose(read_csv(str(out))["time"], [0.0, 0.5, 1.0], rtol=0.0, atol=1e-12)
    code, err = run(capsys, path, "--stop", 1, "--step", 0.3, "--build-dir", fmu_dir, "--out", out)
    assert code == 2
    line = one_error(err)
    assert (
        f"{path}: simulation.output_interval: output interval = 0.5 s must be a positive whole multiple"
        in line
    )
    path.write_text(text.replace('"0.5 s"', '"fast"'))
    line = one_error(run(capsys, path, "--build-dir", fmu_dir, "--out", out)[1])
    assert f"{path}: simulation.output_interval = 'fast' must be a number of seconds" in line
