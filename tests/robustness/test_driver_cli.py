"""The driver and the CLI lose nothing, and every user error is one message (issue 9, slice B).

Unit failures are injected at the ctypes level (the raw FMI function answers a status and
the unit's own logger callback carries the reason), so the driver's handling is tested
whatever the units themselves do; signals are real signals to a real `lorentz-fmu` process.
"""

from __future__ import annotations

import gc
import math
import os
import random
import signal
import subprocess
import sys
import textwrap
import threading
import time
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException
from lorentz_fmu import api, cli
from lorentz_fmu.cosim import CoSimulationError, coupling, simulate
from lorentz_fmu.cosim import master as cosim_master
from lorentz_fmu.cosim.instance import FmuInstance

ROOT = Path(__file__).resolve().parents[2]
SCENARIO = ROOT / "examples" / "reference_spinner.toml"
STEP = 0.1  # s, the reference scenario's communication step
ERROR, FATAL = 3, 4


@pytest.fixture
def units(torque_fmu, attitude_fmu):
    return {"attitude": attitude_fmu, "torque": torque_fmu}


def inject(monkeypatch, instance: str, function: str, after: int, status: int, reason: str) -> list:
    """From its ``after``-th call on, ``instance``'s raw ``function`` (get_real, set_real or
    do_step_raw) logs ``reason`` through the unit's logger callback and answers ``status``.
    Returns the list of units the driver opened."""
    opened = []

    class Faulty(FmuInstance):
        def __init__(self, *args, **kwargs):
            super().__init__(*args, **kwargs)
            opened.append(self)
            if self.instance_name != instance:
                return
            real, calls = getattr(self, function), [0]

            def wrapped(*a):
                calls[0] += 1
                if calls[0] < after:
                    return real(*a)
                self._callbacks.logger(None, instance.encode(), status, b"logStatusError", reason.encode())
                return status

            setattr(self, function, wrapped)

    monkeypatch.setattr(cosim_master, "FmuInstance", Faulty)
    return opened


def fail_time(message: str) -> float:
    return float(message.split(" at t = ")[1].split(" s")[0])


# --- unit failures during a run become CoSimulationError ----------------------------------
@pytest.mark.parametrize(
    ("instance", "fmu", "function", "status", "fmi_name"),
    [
        ("torque", "LorentzTorque.fmu", "get_real", ERROR, "fmi2GetReal"),
        ("attitude", "RigidBodyAttitude.fmu", "set_real", FATAL, "fmi2SetReal"),
        ("torque", "LorentzTorque.fmu", "do_step_raw", ERROR, "fmi2DoStep"),
        ("attitude", "RigidBodyAttitude.fmu", "do_step_raw", FATAL, "fmi2DoStep"),
    ],
)
def test_a_unit_failing_mid_run_names_the_unit_the_time_and_its_reason(
    monkeypatch, units, instance, fmu, function, status, fmi_name
):
    reason = f"injected failure of {function}"
    opened = inject(monkeypatch, instance, function, after=40, status=status, reason=reason)
    with pytest.raises(CoSimulationError) as exc:
        simulate(units, coupling(), stop=100.0, step=STEP, scheme="hold", outputs=["attitude.wz"])
    msg = str(exc.value)
    assert msg.startswith(f"{instance} ({fmu}) ") and fmi_name in msg and reason in msg, msg
    assert ("Error" if status == ERROR else "Fatal") in msg
    rows = exc.value.result
    assert len(rows) > 1 and np.all(np.diff(rows["time"]) > 0)
    # the failing step starts where the recorded rows end
    assert fail_time(msg) == pytest.approx(rows["time"][-1], abs=1e-9)
    assert all(not u._instantiated for u in opened)  # every unit freed


def test_a_unit_in_error_is_not_terminated_and_the_others_are(monkeypatch, units):
    from fmpy.fmi2 import FMU2Slave

    inject(monkeypatch, "torque", "do_step_raw", after=3, status=ERROR, reason="broken")
    terminated, real = [], FMU2Slave.terminate

    def spy(self):
        terminated.append(self.instanceName)
        return real(self)

    monkeypatch.setattr(FMU2Slave, "terminate", spy)
    with pytest.raises(CoSimulationError):
        simulate(units, coupling(), stop=1.0, step=STEP, scheme="hold")
    # FMI 2.0 CS state machine: after fmi2Error only fmi2FreeInstance (or fmi2Reset) is allowed
    assert terminated == ["attitude"]


def test_an_initialization_failure_names_the_unit_that_failed(monkeypatch, units):
    # The second unit fails in enterInitializationMode without logging anything: the
    # message must name it, not the first unit.
    class Faulty(FmuInstance):
        def __init__(self, *a, **k):
            super().__init__(*a, **k)
            if self.instance_name == "torque":

                def refuse():
                    raise FMICallException("fmi2EnterInitializationMode", ERROR)

                self.slave.enterInitializationMode = refuse

    monkeypatch.setattr(cosim_master, "FmuInstance", Faulty)
    with pytest.raises(CoSimulationError) as exc:
        simulate(units, coupling(), stop=1.0, step=STEP)
    msg = str(exc.value)
    assert msg.startswith("torque (LorentzTorque.fmu) ") and "fmi2EnterInitializationMode" in msg, msg
    assert len(exc.value.result) == 0


def test_a_unit_that_cannot_be_instantiated_is_named(tmp_path, units, torque_fmu):
    # A LorentzTorque.fmu without its binaries: fmpy cannot load it.
    broken = tmp_path / "NoBinaries.fmu"
    with zipfile.ZipFile(torque_fmu) as src, zipfile.ZipFile(broken, "w") as dst:
        for item in src.infolist():
            if not item.filename.startswith("binaries/"):
                dst.writestr(item, src.read(item))
    with pytest.raises(CoSimulationError) as exc:
        simulate({**units, "torque": broken}, coupling(), stop=1.0, step=STEP)
    assert str(exc.value).startswith("torque (NoBinaries.fmu) "), str(exc.value)


def test_a_failing_state_save_in_the_predictor_corrector_is_a_cosimulation_error(monkeypatch, units):
    class Faulty(FmuInstance):
        def __init__(self, *a, **k):
            super().__init__(*a, **k)
            if self.instance_name == "attitude":
                real, calls = self.slave.getFMUstate, [0]

                def get_state():
                    calls[0] += 1
                    if calls[0] > 5:
                        self._log(None, b"attitude", ERROR, b"", b"no memory for the state")
                        raise FMICallException("fmi2GetFMUstate", ERROR)
                    return real()

                self.slave.getFMUstate = get_state

    monkeypatch.setattr(cosim_master, "FmuInstance", Faulty)
    with pytest.raises(CoSimulationError) as exc:
        simulate(units, coupling(), stop=10.0, step=STEP, scheme="predictor-corrector")
    msg = str(exc.value)
    assert msg.startswith("attitude (RigidBodyAttitude.fmu) ") and "fmi2GetFMUstate" in msg, msg
    assert "no memory for the state" in msg and len(exc.value.result) == 6


# --- the memory a run needs is checked before it starts ------------------------------------
def test_a_huge_stop_with_a_tiny_step_is_refused_with_the_row_count(monkeypatch, units):
    monkeypatch.setattr(cosim_master, "FmuInstance", None)  # nothing may be instantiated
    stop, step = 6000.0, 1e-9
    rows = math.ceil(stop / step) + 1
    started = time.perf_counter()
    with pytest.raises(ValueError) as exc:
        simulate(units, coupling(), stop=stop, step=step, outputs=["attitude.wz", "torque.MX"])
    assert time.perf_counter() - started < 1.0
    assert str(rows) in str(exc.value) and "memory" in str(exc.value), str(exc.value)


def test_a_step_count_beyond_floating_point_is_refused(units):
    with pytest.raises(ValueError, match="rows"):
        simulate(units, coupling(), stop=1e308, step=1e-300)


# --- the CLI ---------------------------------------------------------------------------------
def run_cli(args: list, capsys) -> tuple[int, str]:
    """cli.main in this process: exit code and stderr (a traceback would raise here)."""
    code = cli.main([str(a) for a in args])
    return code, capsys.readouterr().err


def one_error(err: str) -> str:
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("lorentz-fmu simulate: error: "), err
    return lines[0]


@pytest.fixture
def no_run(monkeypatch):
    """api.simulate_scenario (what the CLI runs) replaced by a recorder: the tests see
    whether a run was started."""
    started = []

    def fake(sc, **kwargs):
        started.append(kwargs)
        raise AssertionError("the run started")

    monkeypatch.setattr(api, "simulate_scenario", fake)
    return started


def read_only_place(tmp_path) -> Path:
    if os.geteuid() == 0:  # root writes through permission bits; sysfs refuses new files
        return Path("/sys/r.csv")
    ro = tmp_path / "ro"
    ro.mkdir(mode=0o500)
    return ro / "r.csv"


@pytest.mark.parametrize("option", ["--out", "--plot"])
@pytest.mark.parametrize("where", ["missing folder", "read-only place", "/dev/full", "a folder"])
def test_output_paths_are_checked_before_the_run(fmu_dir, tmp_path, capsys, no_run, option, where):
    target = {
        "missing folder": tmp_path / "no" / "such" / "r.out",
        "read-only place": read_only_place(tmp_path),
        "/dev/full": Path("/dev/full"),
        "a folder": tmp_path,
    }[where]
    if option == "--plot" and target.suffix == ".csv":
        target = target.with_suffix(".png")
    args = ["simulate", SCENARIO, "--stop", 1, "--build-dir", fmu_dir, option, target]
    if option == "--plot":
        args += ["--out", tmp_path / "r.csv"]
    code, err = run_cli(args, capsys)
    assert code == 2 and not no_run
    line = one_error(err)
    assert option in line and str(target) in line, line


def test_a_plot_format_matplotlib_cannot_write_is_refused_before_the_run(fmu_dir, tmp_path, capsys, no_run):
    args = ["simulate", SCENARIO, "--build-dir", fmu_dir, "--out", tmp_path / "r.csv"]
    code, err = run_cli([*args, "--plot", tmp_path / "figure.xyz"], capsys)
    assert code == 2 and not no_run and "xyz" in one_error(err)


def scenario_file(tmp_path, text: str, name: str = "s.toml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


REF = SCENARIO.read_text()
# Whole parts of the reference scenario, to replace by something of the wrong shape
SIM_TABLE = REF[REF.index("[simulation]") : REF.index("# Gauss-Seidel order")]
TORQUE_PARAMS = REF[REF.index("[units.torque.parameters]") :]
OUTPUTS = REF[REF.index("outputs = [") : REF.index("]", REF.index("outputs = [")) + 1]


@pytest.mark.parametrize(
    ("edit", "words"),
    [
        (("step = 0.1 ", "stpo = 3.0\nstep = 0.1 "), ["simulation", "stpo"]),
        ((SIM_TABLE, "simulation = 5\n"), ["simulation", "5", "table"]),
        ((TORQUE_PARAMS, "parameters = [1, 2]\n"), ["units.torque.parameters", "[1, 2]", "table"]),
        ((OUTPUTS, 'outputs = "attitude.wz"'), ["simulation.outputs", "attitude.wz", "list"]),
        (("[units.torque]", "[conections]\nx = 1\n[units.torque]"), ["conections"]),
        (('fmu = "LorentzTorque"', 'fmu = "LorentzTorque"\nfmuu = 1'), ["units.torque", "fmuu"]),
        (('fmu = "LorentzTorque"', "fmu = 7"), ["units.torque.fmu", "7"]),
        (('frame = "equatorial"', "frame = 1"), ["simulation.frame", "1"]),
        (("step = 0.1 ", "step = nan "), ["simulation.step", "nan"]),
        (("step = 0.1 ", "step = -0.1 "), ["simulation.step", "-0.1"]),
        (("step = 0.1 ", "step = inf "), ["simulation.step", "inf"]),
        (("stop = 5989.0 ", "stop = inf "), ["simulation.stop", "inf"]),
        (("stop = 5989.0 ", "stop = -5.0 "), ["simulation.stop", "-5.0"]),
        (("start = 0.0", "start = nan"), ["simulation.start", "nan"]),
        (("Q = 1e-6 ", "Q = inf "), ["torque.Q", "inf"]),
        (("step = 0.1 ", "step = 1e-9 "), ["simulation.step", "rows", "memory"]),
    ],
)
def test_scenario_mistakes_are_one_message_naming_file_and_key(
    fmu_dir, tmp_path, capsys, no_run, edit, words
):
    assert edit[0] in REF
    path = scenario_file(tmp_path, REF.replace(edit[0], edit[1], 1))
    code, err = run_cli(["simulate", path, "--build-dir", fmu_dir, "--out", tmp_path / "r.csv"], capsys)
    assert code == 2 and not no_run, err
    line = one_error(err)
    assert str(path) in line and all(w in line for w in words), line


def test_connections_of_the_wrong_shape_are_named(fmu_dir, tmp_path, capsys, no_run):
    shapes = [("connections = 3\n", "connections"), ('[[connections]]\nfrom = 1\nto = "x"\n', "from")]
    for text, word in shapes:
        path = scenario_file(tmp_path, text + REF)
        code, err = run_cli(["simulate", path, "--build-dir", fmu_dir], capsys)
        assert code == 2 and word in one_error(err) and str(path) in err, err


@pytest.mark.parametrize(("option", "value"), [("--step", "nan"), ("--stop", "inf"), ("--step", "-1")])
def test_bad_numbers_on_the_command_line_name_the_option(fmu_dir, tmp_path, capsys, no_run, option, value):
    code, err = run_cli(["simulate", SCENARIO, "--build-dir", fmu_dir, option, value], capsys)
    assert code == 2 and option in one_error(err)


def test_a_binary_scenario_is_named(fmu_dir, tmp_path, capsys, no_run):
    path = tmp_path / "s.toml"
    path.write_bytes(bytes(range(256)) * 4)
    code, err = run_cli(["simulate", path, "--build-dir", fmu_dir], capsys)
    assert code == 2 and str(path) in one_error(err)


def test_an_upper_case_ssp_is_run_as_an_ssp(fmu_dir, tmp_path, capsys):
    ssp = tmp_path / "SYSTEM.SSP"
    ssp.write_bytes((fmu_dir / "ChargedSpacecraft.ssp").read_bytes())
    code, err = run_cli(["simulate", ssp, "--stop", 0.3, "--out", tmp_path / "r.csv"], capsys)
    assert code == 0, err
    assert len((tmp_path / "r.csv").read_text().splitlines()) == 1 + 4


def rewrite_ssp(src: Path, dst: Path, replace: dict[str, bytes]) -> Path:
    with zipfile.ZipFile(src) as z, zipfile.ZipFile(dst, "w") as out:
        for item in z.infolist():
            out.writestr(item, replace.get(item.filename, z.read(item)))
    return dst


SSV_NS = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"


def ssv(body: str, ns: str = SSV_NS) -> bytes:
    return (
        f'<?xml version="1.0"?>\n<ssv:ParameterSet xmlns:ssv="{ns}" version="1.0" name="p">'
        f"<ssv:Parameters>{body}</ssv:Parameters></ssv:ParameterSet>"
    ).encode()


@pytest.mark.parametrize(
    ("member", "content", "words"),
    [
        ("SystemStructure.ssd", b"<ssd:SystemStructureDescription", ["SystemStructure.ssd", "XML"]),
        ("SystemStructure.ssd", b"<a/>", ["SystemStructure.ssd"]),
        ("resources/torque.ssv", b"<ssv:ParameterSet><", ["resources/torque.ssv", "XML"]),
        ("resources/torque.ssv", ssv("", ns="urn:not-ssv"), ["resources/torque.ssv", "namespace"]),
        (
            "resources/torque.ssv",
            ssv('<ssv:Parameter name="Q"><ssv:Real value="abc"/></ssv:Parameter>'),
            ["resources/torque.ssv", "Q", "abc"],
        ),
        (
            "resources/torque.ssv",
            ssv('<ssv:Parameter name="Q"><ssv:Boolean value="true"/></ssv:Parameter>'),
            ["resources/torque.ssv", "Q", "Boolean"],
        ),
    ],
)
def test_a_broken_ssp_package_is_one_message(fmu_dir, tmp_path, capsys, no_run, member, content, words):
    ssp = rewrite_ssp(fmu_dir / "ChargedSpacecraft.ssp", tmp_path / "p.ssp", {member: content})
    code, err = run_cli(["simulate", ssp, "--out", tmp_path / "r.csv"], capsys)
    assert code == 2 and not no_run, err
    line = one_error(err)
    assert str(ssp) in line and all(w in line for w in words), line


@pytest.mark.parametrize(
    ("content", "words"),
    [
        (b"<ssv:ParameterSet", ["XML"]),
        (ssv('<ssv:Parameter name="Q"><ssv:Real value="1"/></ssv:Parameter>', ns="urn:x"), ["namespace"]),
        (ssv('<ssv:Parameter name="Q"><ssv:Real value="abc"/></ssv:Parameter>'), ["Q", "abc"]),
        (ssv('<ssv:Parameter name="Q"><ssv:Integer value="1.5"/></ssv:Parameter>'), ["Q", "1.5"]),
        (ssv('<ssv:Parameter name="Q"><ssv:Real/></ssv:Parameter>'), ["Q", "value"]),
        (ssv('<ssv:Parameter name="Qq"><ssv:Real value="1"/></ssv:Parameter>'), ["no parameter 'Qq'"]),
        (ssv('<ssv:Parameter name="Q"><ssv:Integer value="1"/></ssv:Parameter>'), ["'Q' is Real"]),
    ],
)
def test_a_broken_ssv_override_is_one_message(fmu_dir, tmp_path, capsys, no_run, content, words):
    path = tmp_path / "o.ssv"
    path.write_bytes(content)
    ssp = fmu_dir / "ChargedSpacecraft.ssp"
    code, err = run_cli(["simulate", ssp, "--ssv", f"torque={path}", "--out", tmp_path / "r.csv"], capsys)
    assert code == 2 and not no_run, err
    line = one_error(err)
    assert str(path) in line and all(w in line for w in words), line


@pytest.mark.parametrize(
    ("old", "new", "words"),
    [
        (b'stopTime="5989.0"', b'stopTime="abc"', ["stopTime", "abc"]),
        (b'stopTime="5989.0"', b'stopTime="inf"', ["stopTime", "inf"]),
        (b'baseStepSize="0.1"', b'baseStepSize="-0.1"', ["baseStepSize", "-0.1"]),
        (b'baseStepSize="0.1"', b'baseStepSize="1e-12"', ["baseStepSize", "rows"]),
    ],
)
def test_bad_experiment_numbers_in_an_ssp_are_named(fmu_dir, tmp_path, capsys, no_run, old, new, words):
    src = fmu_dir / "ChargedSpacecraft.ssp"
    with zipfile.ZipFile(src) as z:
        ssd = z.read("SystemStructure.ssd")
    assert old in ssd
    ssp = rewrite_ssp(src, tmp_path / "p.ssp", {"SystemStructure.ssd": ssd.replace(old, new)})
    code, err = run_cli(["simulate", ssp, "--out", tmp_path / "r.csv"], capsys)
    assert code == 2 and not no_run, err
    line = one_error(err)
    assert str(ssp) in line and all(w in line for w in words), line


def test_load_ssp_without_a_work_folder_leaves_nothing_behind(fmu_dir, tmp_path, monkeypatch):
    import tempfile

    from lorentz_fmu.ssp import load_ssp

    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    for _ in range(5):
        sc = load_ssp(fmu_dir / "ChargedSpacecraft.ssp")
        assert all(Path(p).is_file() for p in sc.units.values())  # usable while it is held
    del sc
    gc.collect()
    assert list(tmp_path.iterdir()) == []


# --- unit failures and signals in a real `lorentz-fmu simulate` process --------------------
def cli_process(args: list, tmpdir: Path, inject_code: str = "") -> subprocess.Popen:
    code = "\n".join(
        [
            "import sys",
            f"sys.path.insert(0, {str(Path(__file__).parent)!r})",
            "from lorentz_fmu import cli",
            inject_code,
            f"sys.exit(cli.main({[str(a) for a in args]!r}))",
        ]
    )
    env = {**os.environ, "TMPDIR": str(tmpdir)}
    return subprocess.Popen(
        [sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env
    )


def check_csv(path: Path, min_rows: int = 0) -> np.ndarray:
    lines = path.read_text().splitlines()
    assert lines[0].startswith('"time",'), lines[:1]
    t = np.array([float(ln.split(",")[0]) for ln in lines[1:]])
    assert len(t) >= min_rows and np.all(np.diff(t) > 0)
    assert np.allclose(np.diff(t), STEP, atol=1e-9)  # no row lost or doubled
    return t


def test_the_cli_saves_the_rows_when_a_unit_fails_mid_run(fmu_dir, tmp_path):
    inject_code = textwrap.dedent(
        """
        import pytest
        from test_driver_cli import inject
        inject(pytest.MonkeyPatch(), "torque", "get_real", after=30, status=3, reason="sensor gone")
        """
    )
    tmpdir = tmp_path / "tmp"
    tmpdir.mkdir()
    out = tmp_path / "r.csv"
    args = ["simulate", SCENARIO, "--stop", 100, "--scheme", "hold", "--build-dir", fmu_dir, "--out", out]
    proc = cli_process(args, tmpdir, inject_code)
    _stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 1, stderr
    assert "Traceback" not in stderr and "torque (LorentzTorque.fmu)" in stderr and "sensor gone" in stderr
    t = check_csv(out, min_rows=2)
    assert f"{len(t)} rows" in stderr
    assert list(tmpdir.iterdir()) == []


def interrupt_trials(fmu_dir, tmp_path, n: int, seed: int) -> None:
    rng = random.Random(seed)
    ssp = fmu_dir / "ChargedSpacecraft.ssp"
    mid_run = 0  # trials stopped with rows recorded
    for trial in range(n):
        sig = (signal.SIGINT, signal.SIGTERM)[trial % 2]
        scenario = ssp if trial % 4 >= 2 else SCENARIO
        tmpdir = tmp_path / f"tmp{trial}"
        tmpdir.mkdir()
        out = tmp_path / f"r{trial}.csv"
        args = ["simulate", scenario, "--stop", 5989, "--build-dir", fmu_dir, "--out", out]
        proc = cli_process(args, tmpdir)
        lines_read: list[str] = []
        stepping = threading.Event()  # the first progress line: the run is past its set-up

        def read_stderr(stream=proc.stderr, lines=lines_read, event=stepping) -> None:
            for line in stream:
                lines.append(line)
                if " steps, " in line:
                    event.set()

        reader = threading.Thread(target=read_stderr, daemon=True)
        reader.start()
        deadline = time.monotonic() + 60
        if trial % 4 in (1, 2):
            # Half the trials wait for the run to step, so that the mid-run stop is tested whatever
            # the machine's load (the set-up's length varies several-fold on a busy machine).
            stepping.wait(timeout=60)
        else:
            while not any(tmpdir.iterdir()) and time.monotonic() < deadline:  # the units are being set up
                time.sleep(0.005)
        time.sleep(rng.uniform(0.0, 0.8))
        proc.send_signal(sig)
        proc.wait(timeout=120)
        reader.join(timeout=10)
        stderr = "".join(lines_read)
        what = f"trial {trial}, {sig.name}: {stderr}"
        assert proc.returncode == 128 + sig, what
        assert "Traceback" not in stderr and "FMICallException" not in stderr, what
        lines = [ln for ln in stderr.splitlines() if ln.strip() and " steps, " not in ln]  # not progress
        assert len(lines) == 1 and sig.name in lines[0], what
        if "before the run" in lines[0]:  # an .ssp's folder appears while it is being read
            assert not out.exists(), what
        else:
            assert str(out) in lines[0], what
            t = check_csv(out)
            if len(t) and " at t = " in lines[0]:  # stopped at a step boundary: the last row's time
                assert fail_time(lines[0]) == pytest.approx(t[-1], abs=1e-9), what
            mid_run += len(t) > 1
        assert list(tmpdir.iterdir()) == [], what
    assert mid_run >= n // 2  # the signals mostly came while stepping


def test_sigint_and_sigterm_end_the_run_cleanly(fmu_dir, tmp_path):
    interrupt_trials(fmu_dir, tmp_path, n=10, seed=1)


@pytest.mark.slow
def test_sigint_and_sigterm_end_the_run_cleanly_many_times(fmu_dir, tmp_path):
    interrupt_trials(fmu_dir, tmp_path, n=100, seed=2)


def test_libcosim_refuses_a_run_it_could_not_record(fmu_dir):
    pytest.importorskip("libcosimpy")
    from lorentz_fmu.cosim.engines.libcosim import simulate_libcosim

    ssp = fmu_dir / "ChargedSpacecraft.ssp"
    with pytest.raises(ValueError, match=str(math.ceil(6000.0 / 1e-9) + 1)):
        simulate_libcosim(ssp, stop=6000.0, step=1e-9, outputs=["attitude.wz"])
    with pytest.raises(ValueError, match="step = nan s"):
        simulate_libcosim(ssp, stop=1.0, step=float("nan"), outputs=["attitude.wz"])


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_before_the_run_removes_the_packages_folder(fmu_dir, tmp_path, sig):
    # The checks before the run made slow (1.5 s), the signal comes while the .ssp's FMUs
    # sit unpacked in TMPDIR.
    slow = (
        "import time, lorentz_fmu.scenario as s; v = s.validate; "
        "s.validate = lambda sc: (time.sleep(1.5), v(sc))"
    )
    tmpdir = tmp_path / "tmp"
    tmpdir.mkdir()
    out = tmp_path / "r.csv"
    proc = cli_process(["simulate", fmu_dir / "ChargedSpacecraft.ssp", "--out", out], tmpdir, slow)
    deadline = time.monotonic() + 30
    while not any(tmpdir.iterdir()) and time.monotonic() < deadline:
        time.sleep(0.005)
    time.sleep(0.3)
    proc.send_signal(sig)
    _stdout, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 128 + sig, stderr
    assert "Traceback" not in stderr and sig.name in stderr and len(stderr.strip().splitlines()) == 1, stderr
    assert not out.exists() and list(tmpdir.iterdir()) == []


def test_an_overflowing_torque_fails_the_run_with_the_units_reason(fmu_dir, tmp_path):
    # Q = 1e300 C makes the torque infinite: the unit refuses to report it (not a silent zero)
    tmpdir = tmp_path / "tmp"
    tmpdir.mkdir()
    out = tmp_path / "r.csv"
    args = ["simulate", SCENARIO, "--stop", 60, "--set", "torque.Q=1e300"]
    args += ["--build-dir", fmu_dir, "--out", out]
    proc = cli_process(args, tmpdir)
    _stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 1, stderr
    lines = stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in stderr, stderr
    assert lines[0].startswith("lorentz-fmu simulate: torque (LorentzTorque.fmu) ")
    assert "non-finite" in lines[0]
    assert out.read_text().splitlines()[0].startswith('"time",') and list(tmpdir.iterdir()) == []


def test_fmu_unit_does_not_terminate_an_instance_that_answered_fatal(monkeypatch, torque_fmu):
    from fmpy.fmi2 import FMU2Slave

    terminated, real = [], FMU2Slave.terminate
    monkeypatch.setattr(FMU2Slave, "terminate", lambda self: (terminated.append(1), real(self))[1])
    with FmuInstance(torque_fmu, "torque") as u, pytest.raises(FMICallException):
        u.initialize(0.0, values={"e": 1.5})  # out of range: fmi2ExitInitializationMode is Fatal
    assert u.worst_status == FATAL and terminated == []
    with FmuInstance(torque_fmu, "torque") as u:
        u.initialize(0.0)
    assert terminated == [1]  # a healthy instance is terminated


def test_a_signal_whose_exception_a_finalizer_swallows_still_stops_the_command(fmu_dir, tmp_path):
    # The signal arrives while a __del__ runs (as it did in a TemporaryDirectory's cleanup):
    # the interpreter ignores exceptions raised there, the command must not.
    swallow = (
        "import os, signal, lorentz_fmu.scenario as s; v = s.validate\n"
        "class Finalized:\n"
        "    def __del__(self):\n"
        "        os.kill(os.getpid(), signal.SIGTERM)\n"
        "        sum(range(1000))\n"
        "def validate(sc):\n"
        "    Finalized()\n"
        "    return v(sc)\n"
        "s.validate = validate"
    )
    tmpdir = tmp_path / "tmp"
    tmpdir.mkdir()
    out = tmp_path / "r.csv"
    proc = cli_process(["simulate", SCENARIO, "--build-dir", fmu_dir, "--out", out], tmpdir, swallow)
    _stdout, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 128 + signal.SIGTERM, stderr
    expected = "lorentz-fmu simulate: stopped by SIGTERM before the run; nothing written"
    assert stderr.strip().splitlines() == [expected]
    assert not out.exists() and list(tmpdir.iterdir()) == []
