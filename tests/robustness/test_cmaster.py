"""The native engine (slice H) under stress: a real signal during the C loop, the CLI's
--engine, a run of the native engine under valgrind (slow set)."""

from __future__ import annotations

import re
import shutil
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SCENARIO = ROOT / "examples" / "reference_spinner.toml"


@pytest.fixture(scope="module")
def native_dir(tmp_path_factory) -> Path:
    """The native FMUs, built from the checkout's C sources (as tests/native/conftest.py does)."""
    from lorentz_fmu.native_build import build_native

    if not (shutil.which("cc") or shutil.which("gcc")):
        pytest.skip("no C compiler")
    out = tmp_path_factory.mktemp("native")
    build_native(out)
    return out


CHILD = textwrap.dedent(
    """
    import signal, sys
    from lorentz_fmu.cosim import InterruptedRunError, SignalLatch, coupling, simulate
    from lorentz_fmu.cosim.engines.native import engine_library
    engine_library()
    units = {"attitude": sys.argv[1], "torque": sys.argv[2]}
    with SignalLatch() as latch:
        print("running", flush=True)
        try:
            # a simulated day at 0.1 s: far longer than the parent waits
            simulate(units, coupling(), stop=86400.0, step=0.1, engine="native",
                     interrupt=latch, parameters={"torque": {"Q": 1.0}})
        except InterruptedRunError as exc:
            r = exc.result
            ok = all(r["time"][k] == k * 0.1 for k in range(len(r)))
            print("interrupted", exc.signum, len(r), ok, exc, flush=True)
    print("handler restored", signal.getsignal(signal.SIGINT) is signal.default_int_handler)
    """
)


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_during_the_c_loop_ends_the_run_at_a_step_boundary(native_dir, signum):
    child = subprocess.Popen(
        [sys.executable, "-c", CHILD, native_dir / "RigidBodyAttitude.fmu", native_dir / "LorentzTorque.fmu"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=ROOT,
    )
    assert child.stdout.readline().strip() == "running"
    time.sleep(0.5)  # inside the C loop by now (a day takes seconds there)
    child.send_signal(signum)
    out, err = child.communicate(timeout=60)
    assert child.returncode == 0, err
    lines = out.splitlines()
    word, got, rows, times_ok = lines[0].split()[:4]
    assert (word, int(got), times_ok) == ("interrupted", int(signum), "True"), out
    assert 2 <= int(rows) < 864001
    assert f"stopped by {signal.Signals(signum).name} at t = " in lines[0]
    assert lines[1] == "handler restored True"


def cli(*args) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "lorentz_fmu.cli", *map(str, args)],
        capture_output=True,
        text=True,
        cwd=ROOT,
    )


@pytest.fixture
def build_dir(tmp_path, fmu_dir, native_dir) -> Path:
    out = tmp_path / "build"
    shutil.copytree(fmu_dir, out)
    shutil.copytree(native_dir, out / "native")
    return out


def test_cli_engine_native_writes_the_python_engines_csv(build_dir, tmp_path):
    args = (
        "simulate",
        SCENARIO,
        "--stop",
        "30",
        "--set",
        "torque.Q=1.0",
        "--build-dir",
        build_dir,
        "--native",
    )
    py = cli(*args, "--out", tmp_path / "py.csv")
    nat = cli(*args, "--engine", "native", "--out", tmp_path / "nat.csv")
    assert py.returncode == 0 and nat.returncode == 0, (py.stderr, nat.stderr)
    # the same doubles through the same writer: the same file, byte for byte
    assert (tmp_path / "py.csv").read_bytes() == (tmp_path / "nat.csv").read_bytes()


def test_cli_engine_native_with_python_units_is_one_line_exit_2(build_dir, tmp_path):
    proc = cli("simulate", SCENARIO, "--stop", "1", "--build-dir", build_dir, "--engine", "native")
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "--engine native" in lines[0] and "needs an execution tool" in lines[0], (
        proc.stderr
    )
    assert "Traceback" not in proc.stderr


VALGRIND_CHILD = textwrap.dedent(
    """
    import sys
    from lorentz_fmu.cosim import CoSimulationError, coupling, simulate
    from lorentz_fmu.cosim.engines import native
    if sys.argv[3] == "control":  # leak the FMU states: the check must see that
        native.NativeMaster._free_states = lambda self: None
    units = {"attitude": sys.argv[1], "torque": sys.argv[2]}
    for scheme in ("hold", "extrapolate", "predictor-corrector"):
        for algorithm in ("gauss-seidel", "jacobi"):
            simulate(units, coupling(), stop=2.0, step=0.1, engine="native", scheme=scheme,
                     algorithm=algorithm, parameters={"torque": {"Q": 1.0}})
    try:  # a failing run too: the states of the predictor-corrector are freed
        simulate(units, coupling(), stop=200.0, step=0.5, engine="native",
                 parameters={"torque": {"Q": 1e6}, "attitude": {"max_steps": 50}})
    except CoSimulationError:
        print("failed as expected")
    """
)
OURS = ("lorentz_master", "RigidBodyAttitude.so", "LorentzTorque.so")  # frames of our code


def valgrind_reports(native_dir: Path, log: Path, mode: str) -> list[str]:
    """valgrind's error and definite-leak reports that have a frame in our libraries."""
    proc = subprocess.run(
        [
            "valgrind",
            "--num-callers=40",  # deep enough to reach our frames below Python's and ctypes'
            "--leak-check=full",
            "--errors-for-leak-kinds=definite",
            f"--log-file={log}",
            sys.executable,
            "-c",
            VALGRIND_CHILD,
            native_dir / "RigidBodyAttitude.fmu",
            native_dir / "LorentzTorque.fmu",
            mode,
        ],
        capture_output=True,
        text=True,
        cwd=ROOT,
        env={"PYTHONMALLOC": "malloc", "PATH": "/usr/bin:/bin"},
        timeout=1800,
    )
    assert proc.returncode == 0 and "failed as expected" in proc.stdout, proc.stderr
    blocks = re.split(r"\n==\d+== \n", log.read_text())
    kinds = ("Invalid", "uninitialised", "definitely lost")
    return [b for b in blocks if any(s in b for s in OURS) and any(k in b for k in kinds)]


@pytest.mark.slow
@pytest.mark.skipif(shutil.which("valgrind") is None, reason="no valgrind")
def test_the_native_engine_under_valgrind(native_dir, tmp_path):
    # Python itself is noisy under valgrind (its own leaks, the loader's strncmp): only
    # reports with a frame in the engine or the units count. The control run leaks the
    # FMU states on purpose, so the filter is shown to see our frames.
    from lorentz_fmu.cosim.engines.native import engine_library

    engine_library()  # compiled outside valgrind
    leaked = valgrind_reports(native_dir, tmp_path / "control.log", "control")
    assert any("definitely lost" in b and "lfm_run" in b for b in leaked)
    bad = valgrind_reports(native_dir, tmp_path / "vg.log", "run")
    assert not bad, "\n".join(bad[:3])
