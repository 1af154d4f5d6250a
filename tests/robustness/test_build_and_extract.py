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
from lorentz_fmu.fmi import lorentz_torque, rigid_body_attitude
from lxml import etree

ROOT = Path(__file__).resolve().parents[2]
SCHEMA = Path(fmpy.__file__).parent / "schema" / "fmi2" / "fmi2ModelDescription.xsd"
TABLES = {"LorentzTorque": lorentz_torque.VARIABLES, "RigidBodyAttitude": rigid_body_attitude.VARIABLES}
ARTEFACTS = ["LorentzTorque.fmu", "RigidBodyAttitude.fmu", "ChargedSpacecraft.ssp"]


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
    with zipfile.ZipFile(out_dir / "ChargedSpacecraft.ssp") as z:
        assert z.testzip() is None
        for model in TABLES:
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
        raw = build.build_unit(build.UNITS[0], tmp_path / "raw")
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
    _flip_byte_inside(fmu, "resources/lorentz_fmu/attitude.py")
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
    build.build_unit(build.UNITS[1], built)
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


# --- interrupted builds ------------------------------------------------------------------
_BUILD = "import sys; from lorentz_fmu.build import build_all; build_all(sys.argv[1])"


def _seconds(code: str, *args: str) -> float:
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-c", code, *args], check=True, timeout=300)
    return time.perf_counter() - t0


def _kill_builds(out: Path, trials: int, seed: int) -> None:
    rng = random.Random(seed)
    startup = _seconds("import lorentz_fmu.build, lorentz_fmu.ssp, pythonfmu.builder")
    lifetime = _seconds(_BUILD, str(out))  # s, a whole build process
    for _ in range(trials):
        proc = subprocess.Popen([sys.executable, "-c", _BUILD, str(out)])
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
