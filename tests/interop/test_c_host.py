"""Both FMUs in a non-Python host: a small C program (tests/interop/host/host.c) built here with the
system C compiler against the FMI 2.0 headers that fmpy ships, run with the environment
that `lorentz-fmu host-env` prints (the README's recipe), compared with fmpy."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from c_hosting import HOST_CASES, run_c_host
from lorentz_fmu.cosim.instance import FmuInstance

HERE = Path(__file__).resolve().parent
HOST_AGREEMENT_TOL = 1e-12  # same binary, same inputs: the hosts may differ only by round-off


@pytest.fixture(scope="module")
def host(c_host) -> Path:
    return c_host


@pytest.fixture(scope="module")
def host_env() -> dict[str, str]:
    out = subprocess.run(
        [sys.executable, "-m", "lorentz_fmu.cli", "host-env"], capture_output=True, text=True, check=True
    ).stdout
    env = {}
    for line in out.splitlines():
        name, _, value = line.removeprefix("export ").partition("=")
        env[name] = value
    assert set(env) == {"LD_PRELOAD", "PYTHONHOME"}
    return env


CASES = HOST_CASES


@pytest.mark.parametrize("model", sorted(CASES))
def test_c_host_reproduces_fmpy(model, fmu_dir, host, host_env, tmp_path):
    values, outputs, step = CASES[model]
    fmu = fmu_dir / f"{model}.fmu"
    c_rows = run_c_host(host, fmu, model, tmp_path, {**host_env, "PATH": "/usr/bin:/bin"})
    with FmuInstance(fmu, model) as u:
        u.slave.setupExperiment(startTime=0.0)
        u.set(values)
        u.slave.enterInitializationMode()
        u.slave.exitInitializationMode()
        rows = [[0.0, *u.get(outputs)]]
        for k in range(100):
            assert u.do_step(k * step, step) == 0
            rows.append([(k + 1) * step, *u.get(outputs)])
    py_rows = np.array(rows)
    assert c_rows.shape == py_rows.shape == (101, len(outputs) + 1)
    scale = np.abs(py_rows).max(axis=0)
    assert (np.abs(c_rows - py_rows) <= HOST_AGREEMENT_TOL * scale).all()
