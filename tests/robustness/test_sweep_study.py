"""Robustness of a study (slice: sweep): a failing run is a row, not the end of the study;
an interrupted study resumes from its CSV; another study is never mixed into it; bad
--vary is refused before anything runs; a real Dask deployment (scheduler and workers
started as commands) runs it."""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from lorentz_fmu.study import FmuFile, Study, StudyError, parse_vary, plan, read_csv

SCENARIO = Path(__file__).resolve().parents[2] / "examples" / "reference_spinner.toml"
STOP, STEP = 5.0, 0.5  # s: the studies here test bookkeeping, not physics


@pytest.fixture(scope="module")
def study(fmu_dir) -> Study:
    return Study.from_scenario(SCENARIO, stop_time=STOP, step_size=STEP, build_dir=fmu_dir)


def _rows(path: Path) -> list[dict]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def test_a_failed_run_is_recorded_and_the_study_goes_on(study, tmp_path):
    points = plan([parse_vary("torque.e=0.001,1.5,0.01")])
    rows = study.run(points, tmp_path / "s.csv", executor="serial")
    assert [r["status"] for r in rows][::2] == ["ok", "ok"]
    bad = rows[1]["status"]
    assert bad.startswith("failed: ") and "e = 1.5" in bad and "0 <= e < 1" in bad  # the unit's reason
    assert all(v != v for v in (rows[1]["drift_deg"], rows[1]["peak_torque_Nm"]))  # NaN, not a number
    assert [r["status"][:6] for r in _rows(tmp_path / "s.csv")] == ["ok", "failed", "ok"]


def test_parquet_beside_the_csv_or_a_clear_message(study, tmp_path, monkeypatch):
    pq = pytest.importorskip("pyarrow.parquet")
    points = plan([parse_vary("torque.Q=0,1")])
    rows = study.run(points, tmp_path / "s.parquet", executor="serial")
    table = pq.read_table(tmp_path / "s.parquet").to_pydict()
    assert table["torque.Q"] == [0.0, 1.0] and table["drift_deg"] == [r["drift_deg"] for r in rows]
    assert [r["drift_deg"] for r in read_csv(tmp_path / "s.csv")] == table[
        "drift_deg"
    ]  # the record beside it
    import lorentz_fmu.study as study_module

    monkeypatch.setattr(study_module, "parquet_available", lambda: False)
    with pytest.raises(StudyError, match=r"t.parquet: writing Parquet needs pyarrow \(pip install pyarrow\)"):
        study.run(points, tmp_path / "t.parquet", executor="serial")
    assert not (tmp_path / "t.csv").exists()


class _LatchAfter:
    """Stands for a SignalLatch that caught SIGINT once ``n`` runs were done."""

    def __init__(self, n: int):
        self.n, self.signum = n, 0

    def progress(self, done: int, total: int, failed: int) -> None:
        if done >= self.n:
            self.signum = signal.SIGINT


def test_interrupted_study_resumes_skipping_the_runs_done(study, tmp_path):
    out = tmp_path / "s.csv"
    points = plan([parse_vary("torque.Q=0,1e-3,1e-2,1e-1,1")])
    latch = _LatchAfter(2)
    first = study.run(points, out, executor="serial", progress=latch.progress, interrupt=latch)
    assert len(first) == 2 and len(_rows(out)) == 2  # the record holds what finished
    # Mark a finished row so that a re-run of it would show; and a failed row, which runs again.
    kept = _rows(out)
    kept[0]["wall_s"] = "1234.5"
    kept[1]["status"] = "failed: lost worker"
    with open(out, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(kept[0]))
        w.writeheader()
        w.writerows(kept)
    done_before = []
    second = study.run(points, out, executor="serial", progress=lambda d, n, f: done_before.append(d))
    assert done_before[0] == 1  # one run skipped: the ok one
    assert [r["status"] for r in second] == ["ok"] * 5
    assert second[0]["wall_s"] == 1234.5  # not run again
    assert second[1]["wall_s"] < 60  # run again
    assert [float(r["torque.Q"]) for r in _rows(out)] == [0, 1e-3, 1e-2, 1e-1, 1]  # plan order, once each
    # A larger plan over the same study runs only the new points.
    more = plan([parse_vary("torque.Q=0,1e-3,1e-2,1e-1,1,10")])
    third = study.run(more, out, executor="serial")
    assert [r["wall_s"] for r in third[:5]] == [r["wall_s"] for r in second]
    assert len(read_csv(out)) == 6


def test_another_study_is_refused_not_mixed(study, fmu_dir, tmp_path):
    out = tmp_path / "s.csv"
    points = plan([parse_vary("torque.Q=0,1")])
    study.run(points, out, executor="serial")
    other = Study.from_scenario(SCENARIO, stop_time=2 * STOP, step_size=STEP, build_dir=fmu_dir)
    with pytest.raises(StudyError, match=r"holds another study \(stop: was 5.0, now 10.0\)"):
        other.run(points, out, executor="serial")
    fixed = Study.from_scenario(
        SCENARIO, stop_time=STOP, step_size=STEP, sets=["torque.d=2"], build_dir=fmu_dir
    )
    with pytest.raises(StudyError, match=r"holds another study \(fixed torque.d: was 1.0, now 2.0\)"):
        fixed.run(points, out, executor="serial")
    with pytest.raises(StudyError, match=r"varied: was \['torque.Q'\], now \['torque.d'\]"):
        study.run(plan([parse_vary("torque.d=1,2")]), out, executor="serial")
    assert json.loads((tmp_path / "s.csv.study.json").read_text())["stop"] == STOP  # untouched
    stray = tmp_path / "stray.csv"
    stray.write_text("time,x\n0,1\n")
    with pytest.raises(StudyError, match=r"no stray\.csv\.study\.json beside it"):
        study.run(points, stray, executor="serial")
    assert stray.read_text() == "time,x\n0,1\n"


@pytest.mark.parametrize(
    ("vary", "words"),
    [
        ("sat.Q=1", "--vary sat.Q: unknown unit 'sat' (units: attitude, torque)"),
        ("torque.Qq=1", "--vary torque.Qq: unit 'torque' has no variable 'Qq'"),
        ("torque.MX=1", "torque.MX is an output, not a parameter"),
        (
            "torque.torque_model=linspace:1:2:3",
            "1.5 is not a whole number (torque.torque_model is an Integer)",
        ),
    ],
)
def test_bad_vary_is_refused_before_anything_runs(study, tmp_path, vary, words):
    with pytest.raises(StudyError) as info:
        study.run(plan([parse_vary(vary)]), tmp_path / "s.csv", executor="serial")
    assert words in str(info.value)
    assert not (tmp_path / "s.csv").exists()


def test_cli_errors_are_one_line_exit_2(fmu_dir, tmp_path, capsys):
    from lorentz_fmu.cli import main

    base = [
        "sweep",
        str(SCENARIO),
        "--build-dir",
        str(fmu_dir),
        "--workers",
        "1",
        "--out",
        str(tmp_path / "s.csv"),
    ]
    cases = [
        (["--vary", "torque.Q=logspace:1"], "logspace takes lo:hi:n"),
        (["--vary", "torque.Q=1", "--stop", "-1"], "stop = -1.0 s must be after start"),
        (["--vary", "torque.Q=1", "--plot", str(tmp_path / "p.xyz")], "cannot write a .xyz file"),
        (["--vary", "torque.Q=1", "--samples", "0"], "--samples 0: must be >= 1"),
    ]
    for extra, words in cases:
        assert main([*base, *extra]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and words in err and err.startswith("lorentz-fmu sweep: error: "), err
    assert not (tmp_path / "s.csv").exists()


def _start(cmd: list[str], **kw) -> subprocess.Popen:
    return subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, **kw)


@pytest.mark.slow
def test_sweep_on_a_running_dask_cluster(fmu_dir, tmp_path):
    """`dask scheduler` and `dask worker` started as a deployment starts them, the sweep
    pointed at it with --scheduler; the workers' temp folder is their own, and the FMUs
    arrive there as bytes (they need not share the client's disk)."""
    pytest.importorskip("dask.distributed")
    bindir = Path(sys.executable).parent
    dask = [str(bindir / "dask")] if (bindir / "dask").exists() else [sys.executable, "-m", "dask"]
    file = tmp_path / "scheduler.json"
    worker_tmp = tmp_path / "worker_tmp"
    worker_tmp.mkdir()
    procs = [_start([*dask, "scheduler", "--scheduler-file", str(file), "--port", "0", "--no-dashboard"])]
    try:
        deadline = time.monotonic() + 30
        while not file.exists() and time.monotonic() < deadline:
            time.sleep(0.1)
        address = json.loads(file.read_text())["address"]
        env = {**os.environ, "TMPDIR": str(worker_tmp)}
        procs.append(
            _start(
                [*dask, "worker", address, "--nworkers", "2", "--nthreads", "1", "--no-dashboard"],
                env=env,
                cwd=worker_tmp,
            )
        )
        out = tmp_path / "s.csv"
        args = ["sweep", str(SCENARIO), "--vary", "torque.Q=1e-3,1,10", "--stop", "20", "--step", "0.5"]
        args += ["--build-dir", str(fmu_dir), "--out", str(out), "--scheduler", address]
        r = subprocess.run(
            [sys.executable, "-m", "lorentz_fmu.cli", *args],
            capture_output=True,
            text=True,
            timeout=120,
        )
        assert r.returncode == 0, r.stderr
        assert f"on the cluster at {address}" in r.stdout
        shipped = sorted(p.name for p in (worker_tmp / "lorentz-fmu-sweep").glob("*/*.fmu"))
        assert shipped == ["LorentzTorque.fmu", "RigidBodyAttitude.fmu"]
        study = Study.from_scenario(SCENARIO, stop_time=20.0, step_size=0.5, build_dir=fmu_dir)
        direct = study.run(plan([parse_vary("torque.Q=1e-3,1,10")]), executor="serial")
        got = read_csv(out)
        for a, b in zip(got, direct, strict=True):
            assert a["status"] == b["status"] == "ok"
            for k in ("drift_deg", "spin_rate_change_rad_s", "peak_torque_Nm"):
                assert a[k] == b[k]  # the same arithmetic in another process: the same bits
    finally:
        for p in reversed(procs):
            p.send_signal(signal.SIGINT)
        for p in reversed(procs):
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()


@pytest.mark.slow
def test_sigterm_stops_a_dask_study_and_it_resumes(fmu_dir, tmp_path):
    pytest.importorskip("dask.distributed")
    out = tmp_path / "s.csv"
    args = [
        sys.executable,
        "-m",
        "lorentz_fmu.cli",
        "sweep",
        str(SCENARIO),
        "--vary",
        "torque.Q=logspace:-3:1:8",
    ]
    args += [
        "--stop",
        "600",
        "--step",
        "0.5",
        "--workers",
        "2",
        "--build-dir",
        str(fmu_dir),
        "--out",
        str(out),
    ]
    p = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and (not out.exists() or len(_rows(out)) < 2):
        time.sleep(0.1)
    p.send_signal(signal.SIGTERM)
    _, err = p.communicate(timeout=60)
    assert p.returncode == 128 + signal.SIGTERM, err
    assert "stopped by SIGTERM with the finished runs in" in err and "Traceback" not in err
    k = len(_rows(out))
    assert 2 <= k < 8
    r = subprocess.run(args, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert "8 runs (8 ok, 0 failed)" in r.stdout
    assert len(_rows(out)) == 8


class _DyingFmu(FmuFile):
    """An FMU whose worker process dies as it writes it: a crash no Python code survives."""

    def materialize(self):
        os._exit(70)


@pytest.mark.slow
def test_a_worker_that_dies_is_a_failed_row(study, tmp_path, monkeypatch):
    pytest.importorskip("dask.distributed")
    import dask

    files = {n: _DyingFmu(f.name, f.sha256, f.data) for n, f in study.fmu_files().items()}
    monkeypatch.setattr(study, "fmu_files", lambda: files)
    with dask.config.set({"distributed.scheduler.allowed-failures": 0}):  # no retries: one death
        rows = study.run(plan([parse_vary("torque.Q=1")]), tmp_path / "s.csv", workers=1, executor="dask")
    assert rows[0]["status"].startswith("failed: KilledWorker"), rows[0]["status"]
    assert _rows(tmp_path / "s.csv")[0]["status"].startswith("failed: KilledWorker")
