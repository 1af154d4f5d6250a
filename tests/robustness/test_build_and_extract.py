"""Builds that are atomic and safe to run concurrently; extraction under any temp path.

Issue 9: two `simulate` runs on an empty build dir failed in 7 of 9 trials; an interrupted
build left artefacts the currency check accepted; an extraction path with a non-ASCII
letter, ``%``, ``#`` or ``?`` segfaulted in fmi2Instantiate. Whatever can crash runs in a
child process; the tests assert on its exit code and output.
"""

from __future__ import annotations

import os
import random
import shutil
import signal
import subprocess
import sys
import textwrap
import time
import zipfile
from pathlib import Path

import fmpy
import pytest
from lorentz_fmu import build
from lorentz_fmu.fmi import charge_controller, environment_torques, lorentz_torque, rigid_body_attitude
from lxml import etree

ROOT = Path(__file__).resolve().parents[2]
SCHEMA = Path(fmpy.__file__).parent / "schema" / "fmi2" / "fmi2ModelDescription.xsd"
TABLES = {
    "LorentzTorque": lorentz_torque.VARIABLES,
    "RigidBodyAttitude": rigid_body_attitude.VARIABLES,
    "EnvironmentTorques": environment_torques.VARIABLES,
    "ChargeController": charge_controller.VARIABLES,
}
SSP_UNITS = {  # the units each package embeds (not the controller)
    "ChargedSpacecraft.ssp": ("LorentzTorque", "RigidBodyAttitude"),
    "ChargedSpacecraftEnvironment.ssp": ("LorentzTorque", "RigidBodyAttitude", "EnvironmentTorques"),
}
ARTEFACTS = [
    "LorentzTorque.fmu",
    "RigidBodyAttitude.fmu",
    "EnvironmentTorques.fmu",
    "ChargeController.fmu",
    *SSP_UNITS,
]


def run_child(
    code: str, *args: str, env: dict | None = None, timeout: float = 300
) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code), *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        env={**os.environ, **(env or {})},
    )


def assert_sound(out_dir: Path) -> None:
    """Independent of build.why_not_current: each FMU reads whole, its modelDescription
    validates against the FMI 2.0 schema and gives every variable the unit of its table,
    and the SSP embeds exactly the FMUs beside it."""
    schema = etree.XMLSchema(etree.parse(str(SCHEMA)))
    for model, table in TABLES.items():
        with zipfile.ZipFile(out_dir / f"{model}.fmu") as z:
            assert z.testzip() is None
            doc = etree.fromstring(z.read("modelDescription.xml"))
        assert schema.validate(doc), schema.error_log
        units = {sv.get("name"): sv[0].get("unit") for sv in doc.iter("ScalarVariable")}
        assert units == {v.name: (v.unit if v.type == "Real" else None) for v in table}
    for ssp, models in SSP_UNITS.items():
        with zipfile.ZipFile(out_dir / ssp) as z:
            assert z.testzip() is None
            for model in models:
                assert z.read(f"resources/{model}.fmu") == (out_dir / f"{model}.fmu").read_bytes()


@pytest.fixture
def built(tmp_path, fmu_dir) -> Path:
    """A private copy of a current build (tests damage it)."""
    out = tmp_path / "build"
    shutil.copytree(fmu_dir, out)
    assert build.ensure_built(out) is False
    return out


# --- the currency check rejects half-written artefacts -----------------------------------
def test_currency_check_rejects_pythonfmus_raw_model_description(built, tmp_path, monkeypatch):
    # The torque FMU as pythonfmu writes it, before model_description.complete: what a
    # build killed between the two leaves.
    from lorentz_fmu.fmi import model_description

    with monkeypatch.context() as m:
        m.setattr(model_description, "complete", lambda xml, *args, **kwargs: xml)
        m.setattr(build, "why_not_current", lambda *args: None, raising=False)  # the build's own check
        raw = build.build_unit(build.FMU_TARGETS[0], tmp_path / "raw")
    with zipfile.ZipFile(raw) as z:
        assert b"UnitDefinitions" not in z.read("modelDescription.xml")
    shutil.copy(raw, built / "LorentzTorque.fmu")
    assert not build.is_current(built / "LorentzTorque.fmu")
    assert build.ensure_built(built) is True
    assert_sound(built)


def _flip_byte_inside(path: Path, member: str) -> None:
    with zipfile.ZipFile(path) as z:
        info = z.getinfo(member)
    data = bytearray(path.read_bytes())
    # local header: 30 bytes + name + extra, then the member's (compressed) data
    name_len = int.from_bytes(data[info.header_offset + 26 : info.header_offset + 28], "little")
    extra_len = int.from_bytes(data[info.header_offset + 28 : info.header_offset + 30], "little")
    start = info.header_offset + 30 + name_len + extra_len
    data[start + info.compress_size // 2] ^= 0x55
    path.write_bytes(bytes(data))


def test_currency_check_rejects_a_bad_crc(built):
    fmu = built / "RigidBodyAttitude.fmu"
    _flip_byte_inside(fmu, "resources/lorentz_fmu/physics/attitude.py")
    assert not build.is_current(fmu)
    assert build.ensure_built(built) is True
    assert_sound(built)


@pytest.mark.parametrize("name", ARTEFACTS)
def test_currency_check_rejects_a_truncated_file(built, name):
    path = built / name
    path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
    assert build.ensure_built(built) is True
    assert_sound(built)


def test_currency_check_rejects_an_ssp_with_a_damaged_embedded_fmu(built):
    _flip_byte_inside(built / "ChargedSpacecraft.ssp", "resources/LorentzTorque.fmu")
    assert build.ensure_built(built) is True
    assert_sound(built)


def test_currency_check_rejects_an_ssp_embedding_other_fmus(built):
    # The FMUs were rebuilt after the SSP was written (an interrupted `build`): the SSP's
    # embedded FMUs, though sound, are not the ones beside it.
    before = (built / "ChargedSpacecraft.ssp").read_bytes()
    build.build_unit(build.FMU_TARGETS[1], built)
    assert (built / "ChargedSpacecraft.ssp").read_bytes() == before
    assert build.ensure_built(built) is True
    assert_sound(built)


def test_currency_check_rejects_a_missing_ssp(built):
    (built / "ChargedSpacecraft.ssp").unlink()
    assert build.ensure_built(built) is True
    assert_sound(built)


# --- concurrent builds -------------------------------------------------------------------
_RACE = """
    import sys, time
    from lorentz_fmu.build import ensure_built
    start = float(sys.argv[2])
    while time.time() < start:  # all start together
        time.sleep(0.001)
    print("built" if ensure_built(sys.argv[1]) else "current")
"""


def test_concurrent_ensure_built_builds_once_and_the_others_wait(tmp_path):
    out = tmp_path / "empty"
    start = time.time() + 3.0  # s, enough for every child to import
    procs = [
        subprocess.Popen(
            [sys.executable, "-c", textwrap.dedent(_RACE), str(out), repr(start)],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        for _ in range(3)
    ]
    results = [p.communicate(timeout=300) for p in procs]
    assert [p.returncode for p in procs] == [0, 0, 0], [err for _, err in results]
    assert sorted(o.strip() for o, _ in results) == ["built", "current", "current"]
    assert sorted(p.name for p in out.iterdir()) == sorted(ARTEFACTS)  # no work folder left
    assert_sound(out)


def test_two_simulate_runs_on_an_empty_build_dir_both_succeed(tmp_path):
    out = tmp_path / "empty"
    cmd = [sys.executable, "-m", "lorentz_fmu.cli", "simulate", str(ROOT / "examples/reference_spinner.toml")]
    cmd += ["--build-dir", str(out), "--stop", "1"]
    procs = [
        subprocess.Popen([*cmd, "--out", str(tmp_path / f"run{i}.csv")], stderr=subprocess.PIPE, text=True)
        for i in range(2)
    ]
    errs = [p.communicate(timeout=300)[1] for p in procs]
    assert [p.returncode for p in procs] == [0, 0], errs
    assert (tmp_path / "run0.csv").read_text() == (tmp_path / "run1.csv").read_text()
    assert sum("built the units" in e for e in errs) == 1  # the second waited and found them current
    assert_sound(out)


def test_a_second_build_waits_for_the_lock_holder(tmp_path):
    out = tmp_path / "held"
    hold = """
        import sys, time
        from lorentz_fmu.build import build_lock
        with build_lock(sys.argv[1]):
            print("held", flush=True)
            time.sleep(2.0)
    """
    holder = subprocess.Popen(
        [sys.executable, "-c", textwrap.dedent(hold), str(out)], stdout=subprocess.PIPE, text=True
    )
    assert holder.stdout.readline().strip() == "held"
    t0 = time.perf_counter()
    assert build.ensure_built(out) is True
    waited = time.perf_counter() - t0
    holder.wait(timeout=60)
    assert waited > 1.0  # s: it waited for the holder's remaining ~2 s rather than building beside it
    assert_sound(out)


def test_the_lock_falls_back_to_a_lock_file_where_folders_cannot_be_locked(tmp_path, monkeypatch):
    # As on NFS, where flock is an fcntl lock and needs a descriptor open for writing.
    import errno
    import fcntl
    import stat

    real = fcntl.flock

    def flock(fd, op):
        if stat.S_ISDIR(os.fstat(fd).st_mode):
            raise OSError(errno.EBADF, "Bad file descriptor")
        return real(fd, op)

    monkeypatch.setattr(build.fcntl, "flock", flock)
    out = tmp_path / "nfs"
    with build.build_lock(out):
        assert (out / build.LOCK_FILE).is_file()
        holder = run_child(
            "import sys; from lorentz_fmu.build import LOCK_FILE; import fcntl, os\n"
            "fd = os.open(os.path.join(sys.argv[1], LOCK_FILE), os.O_RDWR)\n"
            "try:\n    fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)\nexcept BlockingIOError:\n"
            "    print('held')",
            str(out),
        )
        assert holder.stdout.strip() == "held"  # another process sees the lock
    assert build.ensure_built(out) is True
    assert_sound(out)


# --- interrupted builds ------------------------------------------------------------------
_BUILD = "import sys; from lorentz_fmu.build import build_all; build_all(sys.argv[1])"


def _seconds(code: str, *args: str, env: dict) -> float:
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-c", code, *args], check=True, timeout=300, env=env)
    return time.perf_counter() - t0


def _kill_builds(out: Path, trials: int, seed: int) -> None:
    rng = random.Random(seed)
    tmp = out.parent / "tmp"  # pythonfmu's own temp folders, which a SIGKILL leaves behind
    tmp.mkdir()
    env = {**os.environ, "TMPDIR": str(tmp)}
    startup = _seconds("import lorentz_fmu.build, lorentz_fmu.ssp, pythonfmu.builder", env=env)
    lifetime = _seconds(_BUILD, str(out), env=env)  # s, a whole build process
    for _ in range(trials):
        proc = subprocess.Popen([sys.executable, "-c", _BUILD, str(out)], env=env)
        time.sleep(rng.uniform(0.8 * startup, 1.1 * lifetime))  # kill while it writes
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=60)
        # The next run finds current, sound artefacts or rebuilds them: never a broken unit.
        build.ensure_built(out)
        assert_sound(out)
        left = sorted(p.name for p in out.iterdir())
        assert left == sorted(ARTEFACTS), left  # and the killed build's work folder is gone


def test_a_killed_build_never_leaves_an_accepted_broken_artefact(tmp_path):
    _kill_builds(tmp_path / "out", trials=6, seed=9)


@pytest.mark.slow
def test_a_killed_build_never_leaves_an_accepted_broken_artefact_soak(tmp_path):
    _kill_builds(tmp_path / "out", trials=100, seed=90)


# --- extraction under any temp path ------------------------------------------------------
# Folder names whose resource URI pythonfmu 0.7.0 mis-reads (fmpy percent-encodes them).
UNSAFE = ["tmpü", "tmp%41", "tmp#1", "tmp?1"]
UNSAFE_MORE = ["tmp+1", "tmp@1", "tmp,1", "tmp;1", "tmp=1", "tmp'1", "tmp\u00a0nbsp", "日本"]

_STEP_TORQUE = """
    import sys
    from lorentz_fmu.cosim.instance import FmuInstance
    with FmuInstance(sys.argv[1], "torque", None if len(sys.argv) < 3 else sys.argv[2]) as u:
        u.initialize(0.0)
        assert u.do_step(0.0, 1.0) == 0, u.problems()
        print(*(repr(x) for x in u.get(["MX", "MY", "MZ", "B"])))
"""


@pytest.fixture(scope="module")
def torque_reference(torque_fmu) -> str:
    """The torque unit's outputs after one step, extracted under the ordinary temp dir."""
    proc = run_child(_STEP_TORQUE, str(torque_fmu))
    assert proc.returncode == 0, proc.stderr
    return proc.stdout


@pytest.mark.parametrize("name", UNSAFE)
def test_fmu_unit_runs_with_an_unsafe_temp_dir(tmp_path, torque_fmu, torque_reference, name):
    tmp = tmp_path / name
    tmp.mkdir()
    proc = run_child(_STEP_TORQUE, str(torque_fmu), env={"TMPDIR": str(tmp)})
    assert proc.returncode == 0, (proc.returncode, proc.stderr[-2000:])  # was -11 (SIGSEGV)
    assert proc.stdout == torque_reference  # the same numbers, bit for bit
    assert list(tmp.iterdir()) == []  # it extracted elsewhere and removed that at close


@pytest.mark.slow
@pytest.mark.parametrize("name", UNSAFE_MORE)
def test_fmu_unit_runs_with_an_unsafe_temp_dir_more(tmp_path, torque_fmu, torque_reference, name):
    test_fmu_unit_runs_with_an_unsafe_temp_dir(tmp_path, torque_fmu, torque_reference, name)


def test_simulate_runs_with_an_unsafe_temp_dir(tmp_path, fmu_dir):
    def simulate(tmpdir: Path, out: Path) -> str:
        cmd = [
            sys.executable,
            "-m",
            "lorentz_fmu.cli",
            "simulate",
            str(ROOT / "examples/reference_spinner.toml"),
        ]
        cmd += ["--build-dir", str(fmu_dir), "--stop", "1", "--out", str(out)]
        proc = subprocess.run(
            cmd, capture_output=True, text=True, timeout=300, env={**os.environ, "TMPDIR": str(tmpdir)}
        )
        assert proc.returncode == 0, (proc.returncode, proc.stderr[-2000:])
        return out.read_text()

    (tmp_path / "plain").mkdir()
    (tmp_path / "tmpü").mkdir()
    ref = simulate(tmp_path / "plain", tmp_path / "plain.csv")
    assert simulate(tmp_path / "tmpü", tmp_path / "unsafe.csv") == ref


_REFUSE = """
    import sys
    from lorentz_fmu.cosim.instance import FmuInstance
    try:
        FmuInstance(sys.argv[1], "torque", sys.argv[2])
    except ValueError as exc:  # ExtractionPathError; the CLI reports a ValueError in one line
        print(type(exc).__name__, exc)
"""


def test_fmu_unit_refuses_an_unsafe_unzip_dir_with_a_message(tmp_path, torque_fmu):
    target = tmp_path / "tmpü" / "torque"
    zipfile.ZipFile(torque_fmu).extractall(target)
    proc = run_child(_REFUSE, str(torque_fmu), str(target))
    assert proc.returncode == 0, (proc.returncode, proc.stderr[-2000:])  # was -11 (SIGSEGV)
    assert proc.stdout.startswith("ExtractionPathError")
    assert str(target) in proc.stdout and "'ü'" in proc.stdout and "pythonfmu" in proc.stdout


def test_fmu_unit_refuses_resources_without_the_loader_file(tmp_path, torque_fmu):
    target = tmp_path / "torque"
    zipfile.ZipFile(torque_fmu).extractall(target)
    (target / "resources" / "slavemodule.txt").unlink()
    proc = run_child(_REFUSE, str(torque_fmu), str(target))
    assert proc.returncode == 0, (proc.returncode, proc.stderr[-2000:])  # was -11 (SIGSEGV)
    assert proc.stdout.startswith("ExtractionPathError") and "slavemodule.txt" in proc.stdout


def test_fmu_unit_refuses_another_builds_folder(tmp_path, torque_fmu):
    # Another build of the same unit (an older extraction, say) has the same binary name,
    # so fmpy loads it, and pythonfmu checks no GUID: it would run that build's physics.
    other = build.build_unit(build.FMU_TARGETS[0], tmp_path / "other")
    target = tmp_path / "other-torque"
    zipfile.ZipFile(other).extractall(target)
    proc = run_child(_REFUSE, str(torque_fmu), str(target))
    assert proc.returncode == 0, (proc.returncode, proc.stderr[-2000:])
    assert proc.stdout.startswith("ExtractionPathError") and "another FMU" in proc.stdout


def test_fmpy_simulate_fmu_runs_from_extract_fmu_with_an_unsafe_temp_dir(tmp_path, torque_fmu):
    # The recipe the README gives for plain fmpy: extract with lorentz_fmu, pass the folder.
    tmp = tmp_path / "tmpü"
    tmp.mkdir()
    probe = """
        import shutil, sys, fmpy
        from lorentz_fmu.extraction import extract_fmu
        folder = extract_fmu(sys.argv[1])
        try:
            res = fmpy.simulate_fmu(folder, stop_time=1.0, output_interval=0.5, output=["B"])
        finally:
            shutil.rmtree(folder)
        print(repr(float(res["B"][-1])))
    """
    proc = run_child(probe, str(torque_fmu), env={"TMPDIR": str(tmp)})
    assert proc.returncode == 0, (proc.returncode, proc.stderr[-2000:])
    b = float(proc.stdout)
    assert 1e-6 < b < 1e-4  # T: a geomagnetic field magnitude at 750 km (about 25 µT)


# --- what pythonfmu 0.7.0's binary does with a resource location -------------------------
_INSTANTIATE = """
    import sys
    from ctypes import byref
    from fmpy import read_model_description
    from fmpy.fmi1 import calloc, free
    from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                           fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, fmi2CoSimulation)
    unzip, location = sys.argv[1], sys.argv[2]
    md = read_model_description(unzip + "/modelDescription.xml")
    s = FMU2Slave(guid=md.guid, unzipDirectory=unzip, modelIdentifier=md.coSimulation.modelIdentifier,
                  instanceName="probe")
    cb = fmi2CallbackFunctions()
    cb.logger = fmi2CallbackLoggerTYPE(lambda *a: None)
    cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    arg = None if location == "NULL" else location.encode()
    c = s.fmi2Instantiate(b"probe", fmi2CoSimulation, md.guid.encode(), arg, byref(cb), 0, 1)
    print("instantiated" if c else "NULL")
    if c:
        s.fmi2FreeInstance(c)
"""


def _instantiate(unzip: Path, location: str) -> str:
    proc = run_child(_INSTANTIATE, str(unzip), location)
    if proc.returncode < 0:
        return signal.Signals(-proc.returncode).name
    assert proc.returncode == 0, proc.stderr[-2000:]
    return proc.stdout.strip()


@pytest.fixture(scope="module")
def unzipped(tmp_path_factory, torque_fmu) -> Path:
    target = tmp_path_factory.mktemp("unzipped") / "torque"
    zipfile.ZipFile(torque_fmu).extractall(target)
    return target


# What the README states: pythonfmu 0.7.0 deletes "file://", decodes "%20" and nothing else,
# and crashes (SIGSEGV, or SIGABRT for NULL) when the folder it gets has no loader file.
LOCATIONS = {
    "file URI": ("file://{r}", "instantiated"),
    "plain path": ("{r}", "instantiated"),
    "trailing slash": ("file://{r}/", "instantiated"),
    "NULL": ("NULL", "SIGABRT"),
    "empty": ("", "SIGSEGV"),
    "missing folder": ("file:///nonexistent/resources", "SIGSEGV"),
    "folder without resources": ("file://{u}", "SIGSEGV"),
    "file://localhost": ("file://localhost{r}", "SIGSEGV"),
    "file:/ form": ("file:{r}", "SIGSEGV"),
    "percent-encoded letters": ("file://{r_pct}", "SIGSEGV"),
}
DEFAULT_LOCATIONS = ["file URI", "empty", "percent-encoded letters"]


def _location(unzip: Path, template: str) -> str:
    r = str(unzip / "resources")
    return template.format(r=r, u=unzip.parent, r_pct=r.replace("r", "%72"))


@pytest.mark.parametrize("case", DEFAULT_LOCATIONS)
def test_pythonfmu_resource_location_handling(unzipped, case):
    template, expected = LOCATIONS[case]
    assert _instantiate(unzipped, _location(unzipped, template)) == expected


@pytest.mark.slow
@pytest.mark.parametrize("case", [c for c in LOCATIONS if c not in DEFAULT_LOCATIONS])
def test_pythonfmu_resource_location_handling_all(unzipped, case):
    test_pythonfmu_resource_location_handling(unzipped, case)


def _broken_copy(unzipped: Path, tmp_path: Path, how: str) -> Path:
    target = tmp_path / how
    shutil.copytree(unzipped, target)
    resources = target / "resources"
    entry = resources / f"{(resources / 'slavemodule.txt').read_text().strip()}.py"
    if how == "entry module raises":
        entry.write_text("raise RuntimeError('broken bundle')\n")
    elif how == "entry module missing":
        entry.unlink()
    elif how == "empty slavemodule.txt":
        (resources / "slavemodule.txt").write_text("")
    return target


# The crash needs a missing entry module: one that is found but fails gives a clean NULL.
BROKEN = {
    "entry module raises": "NULL",
    "entry module missing": "SIGSEGV",
    "empty slavemodule.txt": "SIGSEGV",
}


@pytest.mark.parametrize("how", ["entry module raises"])
def test_pythonfmu_broken_resources(unzipped, tmp_path, how):
    target = _broken_copy(unzipped, tmp_path, how)
    assert _instantiate(target, (target / "resources").as_uri()) == BROKEN[how]


@pytest.mark.slow
@pytest.mark.parametrize("how", ["entry module missing", "empty slavemodule.txt"])
def test_pythonfmu_broken_resources_all(unzipped, tmp_path, how):
    test_pythonfmu_broken_resources(unzipped, tmp_path, how)


def _check_unsafe_reason_against_the_binary(tmp_path: Path, torque_fmu: Path, name: str) -> None:
    from lorentz_fmu.extraction import resource_uri, unsafe_reason

    target = tmp_path / name / "torque"
    zipfile.ZipFile(torque_fmu).extractall(target)
    outcome = _instantiate(target, resource_uri(target))  # fmpy's URI for that folder
    assert (outcome == "instantiated") == (unsafe_reason(target) is None), outcome


@pytest.mark.parametrize("name", ["plain-name_1.x~", "a b", "tmpü"])
def test_unsafe_reason_agrees_with_the_binary(tmp_path, torque_fmu, name):
    _check_unsafe_reason_against_the_binary(tmp_path, torque_fmu, name)


@pytest.mark.slow
@pytest.mark.parametrize("name", [*UNSAFE, *UNSAFE_MORE, "x%20y"])
def test_unsafe_reason_agrees_with_the_binary_more(tmp_path, torque_fmu, name):
    _check_unsafe_reason_against_the_binary(tmp_path, torque_fmu, name)
