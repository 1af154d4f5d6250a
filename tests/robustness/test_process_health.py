"""Process health (issue 9): nothing writes into freed memory when a process that used the
units exits, memory stays flat over many instances and FMU-state round trips, and fresh
processes running a coupled session never end abnormally.

Every probe runs in a child process (sys.executable): a heap corruption or a crash there is an
exit code and output here, not a dead test session.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
MB = 1_000_000  # bytes
# The budget: 2,000 instantiate/free cycles or 20,000 state round trips within 1 MB of
# resident set. The short default runs hold the same growth per cycle.
RSS_BUDGET = 1 * MB
FULL_INSTANCES, FULL_ROUND_TRIPS = 2000, 20_000
SHORT_INSTANCES, SHORT_ROUND_TRIPS = 500, 2000
# Python heap blocks still allocated per cycle. Before the fixes an instance left 22 (the
# loader's class scan and sys.path entry), a state got into an existing pointer 4-6.
BLOCKS_PER_CYCLE = 1.0

# --- memory probe ------------------------------------------------------------------------
# One FMU2Slave: the library stays loaded and only fmi2Instantiate/fmi2FreeInstance repeat, as
# in a master that instantiates a unit many times. gc.collect() every 100 cycles: the slaves'
# variables hold closures over the instance, so an instance pythonfmu releases is a reference
# cycle that waits for the collector; CPython's full collections come late (after long-lived
# objects grew by a quarter), which alone swings the resident set by about 1.4 MB.
MEMORY_PROBE = r"""
import ctypes, gc, json, os, shutil, sys
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave, fmi2FMUstate

fmu, mode, cycles = sys.argv[1], sys.argv[2], int(sys.argv[3])
md = read_model_description(fmu)
folder = extract(fmu)
PAGE = os.sysconf("SC_PAGE_SIZE")


def rss():
    gc.collect()
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * PAGE


slave = FMU2Slave(guid=md.guid, unzipDirectory=folder,
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName="probe")
if mode == "instances":
    def cycle():
        slave.instantiate()
        slave.fmi2FreeInstance(slave.component)
else:
    slave.instantiate()
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    slave.doStep(0.0, 1.0)
    held = fmi2FMUstate()
    slave.fmi2GetFMUstate(slave.component, ctypes.byref(held))

    def cycle():
        if mode == "fresh":  # a new state each time (fmpy's getFMUState)
            state = slave.getFMUstate()
            slave.setFMUstate(state)
            slave.freeFMUstate(state)
        else:  # fmi2GetFMUstate into the state pointer already held
            slave.fmi2GetFMUstate(slave.component, ctypes.byref(held))
            slave.setFMUstate(held)

for k in range(200):  # warm-up: caches, first-call allocations
    cycle()
    if k % 100 == 99:  # the measured loop's cadence: the allocator's high-water mark is reached here
        gc.collect()
r0, p0 = rss(), len(sys.path)
blocks = []
for k in range(cycles):
    cycle()
    if k % 100 == 99:
        gc.collect()
        blocks.append(sys.getallocatedblocks())
r1, p1 = rss(), len(sys.path)
# Python heap blocks kept per cycle: the slope over the second half (first-use caches excluded)
half = len(blocks) // 2
slope = (blocks[-1] - blocks[half - 1]) / (100 * (len(blocks) - half))
print(json.dumps({"rss": r1 - r0, "blocks_per_cycle": slope, "sys_path": p1 - p0}))
"""


def _memory(fmu: Path, mode: str, cycles: int) -> dict:
    proc = subprocess.run(
        [sys.executable, "-c", MEMORY_PROBE, str(fmu), mode, str(cycles)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, f"probe exit code {proc.returncode}: {proc.stderr[-2000:]}"
    return json.loads(proc.stdout.strip().splitlines()[-1])


def _check_memory(fmu: Path, mode: str, cycles: int, full: int) -> None:
    m = _memory(fmu, mode, cycles)
    budget = RSS_BUDGET * cycles / full
    assert m["rss"] < budget, f"{fmu.stem} {mode}: resident set grew {m['rss']} B in {cycles} cycles"
    kept = m["blocks_per_cycle"]
    assert kept < BLOCKS_PER_CYCLE, f"{fmu.stem} {mode}: {kept} Python heap blocks kept per cycle"
    assert m["sys_path"] == 0, f"{fmu.stem} {mode}: sys.path grew by {m['sys_path']}"


@pytest.mark.parametrize("unit", ["torque_fmu", "attitude_fmu"])
def test_instances_leave_memory_flat(unit, request):
    _check_memory(request.getfixturevalue(unit), "instances", SHORT_INSTANCES, FULL_INSTANCES)


@pytest.mark.parametrize("mode", ["fresh", "reuse"])
@pytest.mark.parametrize("unit", ["torque_fmu", "attitude_fmu"])
def test_state_round_trips_leave_memory_flat(unit, mode, request):
    _check_memory(request.getfixturevalue(unit), mode, SHORT_ROUND_TRIPS, FULL_ROUND_TRIPS)


@pytest.mark.slow
@pytest.mark.parametrize("unit", ["torque_fmu", "attitude_fmu"])
def test_2000_instances_grow_rss_less_than_1_mb(unit, request):
    _check_memory(request.getfixturevalue(unit), "instances", FULL_INSTANCES, FULL_INSTANCES)


@pytest.mark.slow
@pytest.mark.parametrize("mode", ["fresh", "reuse"])
@pytest.mark.parametrize("unit", ["torque_fmu", "attitude_fmu"])
def test_20000_state_round_trips_grow_rss_less_than_1_mb(unit, mode, request):
    _check_memory(request.getfixturevalue(unit), mode, FULL_ROUND_TRIPS, FULL_ROUND_TRIPS)


# --- exit under valgrind ---------------------------------------------------------------
# A plain ctypes host (no fmpy, no numpy: valgrind runs it in seconds) that instantiates the
# unit, steps it, frees it and exits. pythonfmu 0.7.0's unload hook used to write into its own
# freed std::shared_ptr control block at exit; memcheck reports that on every run, where glibc
# noticed it only now and then (abort, "corrupted double-linked list").
EXIT_PROBE = r"""
import ctypes, sys, tempfile, zipfile, xml.etree.ElementTree as ET
from pathlib import Path

fmu = sys.argv[1]
folder = Path(tempfile.mkdtemp())
zipfile.ZipFile(fmu).extractall(folder)
md = ET.parse(folder / "modelDescription.xml").getroot()
model = md.find("CoSimulation").get("modelIdentifier")
lib = ctypes.CDLL(str(folder / "binaries" / "linux64" / (model + ".so")))
LOGGER = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p,
                          ctypes.c_char_p)


class Callbacks(ctypes.Structure):
    _fields_ = [("logger", LOGGER), ("allocate", ctypes.c_void_p), ("free", ctypes.c_void_p),
                ("step_finished", ctypes.c_void_p), ("environment", ctypes.c_void_p)]


log = LOGGER(lambda *args: None)
callbacks = Callbacks(log, None, None, None, None)
lib.fmi2Instantiate.restype = ctypes.c_void_p
lib.fmi2Instantiate.argtypes = [ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_char_p,
                                ctypes.POINTER(Callbacks), ctypes.c_int, ctypes.c_int]
for name in ("fmi2EnterInitializationMode", "fmi2ExitInitializationMode", "fmi2Terminate",
             "fmi2FreeInstance"):
    getattr(lib, name).argtypes = [ctypes.c_void_p]
lib.fmi2SetupExperiment.argtypes = [ctypes.c_void_p, ctypes.c_int, ctypes.c_double, ctypes.c_double,
                                    ctypes.c_int, ctypes.c_double]
lib.fmi2DoStep.argtypes = [ctypes.c_void_p, ctypes.c_double, ctypes.c_double, ctypes.c_int]
c = lib.fmi2Instantiate(b"exit-probe", 1, md.get("guid").encode(), (folder / "resources").as_uri().encode(),
                        ctypes.byref(callbacks), 0, 1)
assert c, "fmi2Instantiate failed"
status = [lib.fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), lib.fmi2EnterInitializationMode(c),
          lib.fmi2ExitInitializationMode(c)]
status += [lib.fmi2DoStep(c, 0.1 * k, 0.1, 1) for k in range(3)]
status.append(lib.fmi2Terminate(c))
lib.fmi2FreeInstance(c)
print("exit probe done, statuses", status)
"""


def _valgrind_errors_in(log: str, needle: str) -> list[str]:
    """memcheck's invalid reads, writes and frees (its reports are blank-line separated) whose
    stack mentions ``needle``. Its "uninitialised value" reports are left out: CPython 3.11
    without valgrind support makes them in its small-int cache from startup on, FMU or not."""
    blocks = re.split(r"^==\d+== ?\n", log, flags=re.M)
    return [b for b in blocks if needle in b and re.search(r"Invalid (read|write|free)|Mismatched free", b)]


requires_valgrind = pytest.mark.skipif(shutil.which("valgrind") is None, reason="valgrind is not installed")
linux_only = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="the Linux binary's exit path")


def _check_exit_under_valgrind(fmu: Path) -> None:
    proc = subprocess.run(
        ["valgrind", "--num-callers=20", sys.executable, "-c", EXIT_PROBE, str(fmu)],
        capture_output=True,
        text=True,
        timeout=600,
        env={**os.environ, "PYTHONMALLOC": "malloc"},  # so memcheck sees each Python object
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "exit probe done, statuses [0, 0, 0, 0, 0, 0, 0]" in proc.stdout
    errors = _valgrind_errors_in(proc.stderr, "binaries/linux64/")
    assert not errors, "memcheck errors in the FMU's library:\n" + "\n".join(errors)[:4000]


# Both units run the same pythonfmu binary and entry module: one by default (valgrind takes
# ~10 s), both in the slow run.
@pytest.mark.parametrize("unit", ["torque_fmu", pytest.param("attitude_fmu", marks=pytest.mark.slow)])
@requires_valgrind
@linux_only
def test_exit_writes_nothing_into_freed_memory(unit, request):
    _check_exit_under_valgrind(request.getfixturevalue(unit))


# --- soak ---------------------------------------------------------------------------------
def _soak(runs: int, steps: int, fmu_dir: Path) -> str:
    proc = subprocess.run(
        [
            sys.executable,
            str(HERE / "soak.py"),
            f"--runs={runs}",
            f"--steps={steps}",
            "--jobs=2",
            f"--fmu-dir={fmu_dir}",
        ],
        capture_output=True,
        text=True,
        timeout=3600,
    )
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    return proc.stdout


def test_soak_of_fresh_processes_has_no_abnormal_exit(fmu_dir):
    out = _soak(10, 100, fmu_dir)
    assert "10 runs" in out and ", 0 abnormal exits" in out, out


@pytest.mark.slow
def test_soak_of_200_fresh_processes_has_no_abnormal_exit(fmu_dir):
    out = _soak(200, 300, fmu_dir)
    assert "200 runs" in out and ", 0 abnormal exits" in out, out


# --- exit of a C host under valgrind --------------------------------------------------------
# There pythonfmu started Python itself, so the FMU leaves its guard alone (resetting it would
# finalize Python under the call); tests/interop/host/host.c resets it after its last instance.
@pytest.mark.slow
@requires_valgrind
@linux_only
def test_c_host_exit_writes_nothing_into_freed_memory(attitude_fmu, c_host, tmp_path):
    import zipfile

    from fmpy import read_model_description

    host = c_host
    env_lines = subprocess.run(
        [sys.executable, "-m", "lorentz_fmu.cli", "host-env"], capture_output=True, text=True, check=True
    ).stdout.splitlines()
    env = dict(line.removeprefix("export ").split("=", 1) for line in env_lines)
    unzipped = tmp_path / "unit"
    zipfile.ZipFile(attitude_fmu).extractall(unzipped)
    md = read_model_description(str(attitude_fmu))
    args = [str(host), str(unzipped), "RigidBodyAttitude", md.guid, "0.1", "3", "0"]
    proc = subprocess.run(
        ["valgrind", *args], capture_output=True, text=True, timeout=600, env={**env, "PATH": "/usr/bin:/bin"}
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert len(proc.stdout.splitlines()) == 4  # t = 0 and three steps
    errors = _valgrind_errors_in(proc.stderr, "binaries/linux64/")
    assert not errors, "memcheck errors in the FMU's library:\n" + "\n".join(errors)[:4000]
