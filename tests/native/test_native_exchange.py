"""The native units in another engine (libcosim, from the SSP package with native units)
and their memory over many instances and FMU states (in a child process, which measures
its own resident set)."""

import subprocess
import sys
import textwrap

import numpy as np
import pytest
from lorentz_fmu.cosim import STATE_OUTPUTS, coupling, simulate
from lorentz_fmu.ssp import write_ssp

COLS = [f"attitude.{v}" for v in STATE_OUTPUTS]
ENGINE_AGREEMENT_TOL = 1e-10  # same Jacobi algorithm, same units: only round-off may differ
RSS_GROWTH_LIMIT_KB = 1024  # kB, for 2,000 instances and 20,000 state round trips of each unit


def test_libcosim_runs_the_ssp_package_with_native_units(native_dir, tmp_path):
    pytest.importorskip("libcosimpy")
    from lorentz_fmu.cosim.engines.libcosim import simulate_libcosim

    stop, h = 10.0, 0.1
    ssp = write_ssp(native_dir, tmp_path / "native.ssp", step=h, parameters={"torque": {"Q": 1.0}})
    lc = simulate_libcosim(ssp, stop, h, COLS)
    units = {"attitude": native_dir / "RigidBodyAttitude.fmu", "torque": native_dir / "LorentzTorque.fmu"}
    ours = simulate(
        units,
        coupling(),
        stop=stop,
        step=h,
        parameters={"torque": {"Q": 1.0}},
        outputs=COLS,
        algorithm="jacobi",
        scheme="hold",  # libcosim holds its inputs over a step
    )
    assert lc["time"][0] == 0.0 and len(lc) == len(ours)  # a start row, like the driver's
    assert np.allclose(lc["time"], ours["time"], rtol=0, atol=1e-9)
    diff = np.column_stack([lc[c] for c in COLS]) - np.column_stack([ours[c] for c in COLS])
    assert np.abs(diff).max() < ENGINE_AGREEMENT_TOL


PROBE = textwrap.dedent(
    """
    import ctypes, resource, sys, zipfile
    from fmpy import read_model_description
    from fmpy.fmi2 import FMU2Slave
    fmu, unzipped = sys.argv[1], sys.argv[2]
    zipfile.ZipFile(fmu).extractall(unzipped)
    md = read_model_description(fmu)
    s = FMU2Slave(guid=md.guid, unzipDirectory=unzipped,
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName="m")

    def rss_kb():
        return int(open("/proc/self/statm").read().split()[1]) * resource.getpagesize() // 1024

    free_instance = s.dll.fmi2FreeInstance  # fmpy's freeInstance also unloads the library

    def cycles(n_inst, n_state):
        for _ in range(n_inst):
            s.instantiate()
            free_instance(s.component)
        s.instantiate()
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        s.exitInitializationMode()
        reuse = s.getFMUstate()
        for _ in range(n_state):
            st = s.getFMUstate()  # fresh pointer
            s.setFMUstate(st)
            s.freeFMUstate(st)
            s.dll.fmi2GetFMUstate(s.component, ctypes.byref(reuse))  # reused pointer
            s.setFMUstate(reuse)
        s.freeFMUstate(reuse)
        s.terminate()
        free_instance(s.component)

    cycles(200, 2000)  # warm up the allocator and fmpy's caches
    before = rss_kb()
    cycles(2000, 20000)
    print(rss_kb() - before)
    """
)


@pytest.mark.parametrize("model", ["LorentzTorque", "RigidBodyAttitude", "ChargedSpacecraft"])
def test_memory_stays_flat_over_instances_and_states(model, native_dir, tmp_path):
    proc = subprocess.run(
        [sys.executable, "-c", PROBE, str(native_dir / f"{model}.fmu"), str(tmp_path / "x")],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert int(proc.stdout.strip()) < RSS_GROWTH_LIMIT_KB
