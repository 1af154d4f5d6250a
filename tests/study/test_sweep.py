"""lorentz-fmu sweep / lorentz_fmu.study: the plan, and each row of a study run on a Dask
LocalCluster against the same run done directly through the API."""

from __future__ import annotations

import csv
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from lorentz_fmu.api import run_scenario
from lorentz_fmu.study import Study, StudyError, parse_vary, plan
from scipy.spatial.transform import Rotation

SCENARIO = Path(__file__).resolve().parents[2] / "examples" / "reference_spinner.toml"
STOP, STEP = 20.0, 0.5  # s: short runs, the torque still moves H measurably at Q >= 1e-3 C


def test_grid_is_every_combination_last_axis_fastest():
    points = plan([parse_vary("torque.Q=logspace:-2:0:3"), parse_vary("torque.torque_model=1,2")])
    expected = [(q, m) for q in (0.01, 0.1, 1.0) for m in (1, 2)]
    assert len(points) == len(expected)
    for p, (q, m) in zip(points, expected, strict=True):
        assert list(p) == ["torque.Q", "torque.torque_model"]
        assert p["torque.Q"] == pytest.approx(q, rel=1e-15)
        assert p["torque.torque_model"] == m and isinstance(p["torque.torque_model"], int)
    decades = plan([parse_vary("torque.Q=logspace:-7:1:9")])
    assert [p["torque.Q"] for p in decades] == [1e-7, 1e-6, 1e-5, 1e-4, 1e-3, 1e-2, 0.1, 1.0, 10.0]  # exactly
    lin = plan([parse_vary("torque.inc=linspace:0:1:5")])
    assert [p["torque.inc"] for p in lin] == [0.0, 0.25, 0.5, 0.75, 1.0]


def test_random_samples_are_seeded_and_in_range():
    axes = [parse_vary("torque.Q=loguniform:1e-6:1"), parse_vary("torque.inc=uniform:0:1.5")]
    a, b = plan(axes, samples=50, seed=7), plan(axes, samples=50, seed=7)
    assert a == b  # the same seed, the same draws
    assert a != plan(axes, samples=50, seed=8)
    q = np.array([p["torque.Q"] for p in a])
    inc = np.array([p["torque.inc"] for p in a])
    assert q.min() >= 1e-6 and q.max() <= 1.0 and inc.min() >= 0.0 and inc.max() <= 1.5
    # loguniform: spread over the decades, not bunched near the top as a uniform draw would be
    assert np.sum(q < 1e-3) >= 10
    # a grid axis crossed with the samples: every grid value meets every draw
    crossed = plan([parse_vary("torque.torque_model=1,2"), axes[0]], samples=3, seed=1)
    assert [p["torque.torque_model"] for p in crossed] == [1, 1, 1, 2, 2, 2]
    assert [p["torque.Q"] for p in crossed[:3]] == [p["torque.Q"] for p in crossed[3:]]


@pytest.mark.parametrize(
    ("vary", "samples", "words"),
    [
        ("torque.Q", None, "expected unit.var=SPEC"),
        ("torque.Q=1e-6,abc", None, "'abc' is not a number"),
        ("torque.Q=logspace:-6:0", None, "logspace takes lo:hi:n"),
        ("torque.Q=linspace:0:1:2.5", None, "n = '2.5' must be a whole number"),
        ("torque.Q=cubic:0:1", None, "unknown SPEC kind 'cubic'"),
        ("torque.Q=loguniform:0:1", 3, "loguniform needs 0 < lo < hi, got lo = 0.0"),
        ("torque.Q=uniform:1:0", 3, "finite lo < hi, got lo = 1.0, hi = 0.0"),
        ("torque.Q=uniform:0:1", None, "need --samples N"),
        ("torque.Q=1,2", 4, "--samples 4: no --vary draws random values"),
    ],
)
def test_bad_specs_name_the_option_and_value(vary, samples, words):
    with pytest.raises(StudyError, match=r"--vary|--samples") as info:
        plan([parse_vary(vary)], samples=samples)
    assert words in str(info.value)


def _direct(fmu_dir: Path, point: dict) -> dict[str, float]:
    """The summary of the same run done directly through the public API, from its columns."""
    att = [f"attitude.{c}" for c in ("HX", "HY", "HZ", "wx", "wy", "wz", "q1", "q2", "q3", "q4")]
    res = run_scenario(
        SCENARIO,
        stop_time=STOP,
        step_size=STEP,
        start_values=point,
        output=[*att, "torque.MX", "torque.MY", "torque.MZ"],
        build_dir=fmu_dir,
    )
    H = np.column_stack([res[c] for c in att[:3]])
    w = np.column_stack([res[c] for c in att[3:6]])
    q = np.column_stack([res[c] for c in att[6:]])
    # the rate about the spin axis, W . H/|H|, with H rotated into B by scipy (scalar-last
    # quaternions; A(q) maps N to B, the inverse of scipy's active rotation): independent of
    # the code's 2 T/|H|
    H_B = Rotation.from_quat(q).inv().apply(H)
    spin = np.sum(w * H_B, axis=1) / np.linalg.norm(H_B, axis=1)
    M = np.column_stack([res[f"torque.{c}"] for c in ("MX", "MY", "MZ")])
    angle = math.atan2(np.linalg.norm(np.cross(H[0], H[-1])), H[0] @ H[-1])
    return {
        "drift_deg": math.degrees(angle),
        "spin_rate_change_rad_s": spin[-1] - spin[0],
        "peak_torque_Nm": np.abs(np.linalg.norm(M, axis=1)).max(),
    }


def test_local_cluster_rows_match_direct_runs(fmu_dir, tmp_path):
    """Four runs, one Dask task each on a two-process LocalCluster: every row is the run
    done directly (same process-independent arithmetic: equal to round-off)."""
    pytest.importorskip("dask.distributed")
    study = Study.from_scenario(SCENARIO, stop_time=STOP, step_size=STEP, build_dir=fmu_dir)
    points = plan([parse_vary("torque.Q=1e-3,1"), parse_vary("torque.torque_model=1,2")])
    out = tmp_path / "study.csv"
    rows = study.run(points, out, workers=2, executor="dask")
    assert [r["status"] for r in rows] == ["ok"] * 4
    for p, row in zip(points, rows, strict=True):
        assert {k: row[k] for k in p} == {k: float(v) if k == "torque.Q" else v for k, v in p.items()}
        want = _direct(fmu_dir, p)
        assert row["drift_deg"] == pytest.approx(want["drift_deg"], rel=1e-9, abs=1e-15)  # deg
        # |W| summed in another order: a few ulps of the 3.56 rad/s spin rate apart at most
        ulps = 4 * np.spacing(3.56)  # rad/s
        assert row["spin_rate_change_rad_s"] == pytest.approx(want["spin_rate_change_rad_s"], abs=ulps)
        assert row["peak_torque_Nm"] == pytest.approx(want["peak_torque_Nm"], rel=1e-12)  # N.m
        assert 0 < row["wall_s"] < 60
    # the effect is the torque's: it grows with Q (a summary that ignored the parameters would not)
    assert rows[2]["drift_deg"] > 100 * rows[0]["drift_deg"] > 0
    with open(out, newline="") as f:
        written = list(csv.DictReader(f))
    assert [float(r["drift_deg"]) for r in written] == [r["drift_deg"] for r in rows]  # full precision


def _cli_without_dask(args: list[str], cwd: Path) -> subprocess.CompletedProcess:
    """The CLI in a child whose `import dask` fails, as where the extra is not installed."""
    code = (
        "import sys; sys.modules['dask'] = sys.modules['distributed'] = None\n"
        "from lorentz_fmu.cli import main; sys.exit(main(sys.argv[1:]))"
    )
    return subprocess.run(
        [sys.executable, "-c", code, *args], cwd=cwd, capture_output=True, text=True, timeout=120
    )


def test_cli_serial_without_dask(fmu_dir, tmp_path):
    common = ["sweep", str(SCENARIO), "--vary", "torque.Q=0,1", "--stop", "5", "--step", "0.5"]
    common += ["--build-dir", str(fmu_dir)]
    done = _cli_without_dask([*common, "--workers", "1", "--out", "s.csv"], tmp_path)
    assert done.returncode == 0, done.stderr
    assert "2 runs (2 ok, 0 failed)" in done.stdout and "serially" in done.stdout
    with open(tmp_path / "s.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert [r["torque.Q"] for r in rows] == ["0.0", "1.0"]
    assert float(rows[0]["peak_torque_Nm"]) == 0.0 < float(rows[1]["peak_torque_Nm"])  # no charge, no torque
    refused = _cli_without_dask([*common, "--workers", "2", "--out", "t.csv"], tmp_path)
    assert refused.returncode == 2
    assert refused.stderr.strip().count("\n") == 0 and "Traceback" not in refused.stderr
    assert "--workers 2 needs Dask" in refused.stderr
    assert not (tmp_path / "t.csv").exists()


def test_a_unit_after_the_spec_is_converted_before_the_runs(fmu_dir):
    study = Study.from_scenario(SCENARIO, stop_time=STOP, step_size=STEP, build_dir=fmu_dir)
    axis = parse_vary("torque.inc=linspace:0:90:3 deg")
    assert axis.unit == "deg" and axis.values() == ["0.0 deg", "45.0 deg", "90.0 deg"]
    points = study.check(plan([axis, parse_vary("torque.a=7000,7500 km")]))
    assert [p["torque.inc"] for p in points[::2]] == [0.0, math.pi / 4, math.pi / 2]  # rad
    assert [p["torque.a"] for p in points[:2]] == [7.0e6, 7.5e6]  # m
    with pytest.raises(
        StudyError,
        match=r"--vary torque.inc = '1 km': 'km' is not a unit of this variable \(declared in rad; units: ",
    ):
        study.check(plan([parse_vary("torque.inc=1 km")]))
    with pytest.raises(StudyError, match="a unit applies to a Real parameter only"):
        study.check(plan([parse_vary("torque.torque_model=1 deg")]))


def test_an_output_interval_keeps_the_final_state_and_bounds_the_peak(fmu_dir):
    points = plan([parse_vary("torque.Q=1e-2,1")])
    every = Study.from_scenario(SCENARIO, stop_time=STOP, step_size=STEP, build_dir=fmu_dir)
    sparse = Study.from_scenario(
        SCENARIO, stop_time=STOP, step_size=STEP, output_interval="3 steps", build_dir=fmu_dir
    )
    assert sparse.job.output_every == 3 and sparse.identity["output_every"] == 3
    for a, b in zip(every.run(points, executor="serial"), sparse.run(points, executor="serial"), strict=True):
        # 40 steps, a row every 3 and the last: the final state is the same step's, bit for bit
        assert a["drift_deg"] == b["drift_deg"] and a["spin_rate_change_rad_s"] == b["spin_rate_change_rad_s"]
        assert 0 < b["peak_torque_Nm"] <= a["peak_torque_Nm"]  # the largest of fewer rows
