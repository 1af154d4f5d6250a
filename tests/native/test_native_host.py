"""The native units outside Python and from their own sources: the plain C host of
tests/interop/host (no LD_PRELOAD, no Python), a short session of each unit under valgrind, and
a copy compiled from the FMU's sources/ with fmpy's build_platform_binary."""

import math
import shutil
import subprocess
import zipfile
from pathlib import Path

import fmpy
import numpy as np
import pytest
from c_hosting import HOST_CASES, compile_c, run_c_host
from fmpy import read_model_description
from lorentz_fmu.cosim.instance import OK, FmuInstance

HERE = Path(__file__).resolve().parent
HEADERS = Path(fmpy.__file__).parent / "c-code"
HOST_REL_TOL = 1e-12  # 1, of each column's largest magnitude: the same arithmetic in both builds


CASES = HOST_CASES


@pytest.mark.parametrize("model", sorted(CASES))
def test_plain_c_host_runs_native_units_without_preload(model, native_dir, fmu_dir, c_host, tmp_path):
    values, outputs, step = CASES[model]
    c_rows = run_c_host(c_host, native_dir / f"{model}.fmu", model, tmp_path, {"PATH": "/usr/bin:/bin"}, 120)
    # the reference: the pythonfmu build of the same unit, through fmpy
    with FmuInstance(fmu_dir / f"{model}.fmu", model) as u:
        u.initialize(0.0, values=values)
        rows = [[0.0, *u.get(outputs)]]
        for k in range(100):
            assert u.do_step(k * step, step) == OK
            rows.append([(k + 1) * step, *u.get(outputs)])
    py_rows = np.array(rows)
    assert c_rows.shape == py_rows.shape
    assert (np.abs(c_rows - py_rows) <= HOST_REL_TOL * np.abs(py_rows).max(axis=0)).all()


SESSIONS = {  # outputs to read, an input to vary (or None), step
    "LorentzTorque": (["Mx", "MX", "B", "f"], "wz", 1.0),
    "RigidBodyAttitude": (["q1", "q4", "wz", "HX", "T_rot"], "MZ", 0.1),
    "ChargedSpacecraft": (["q1", "wz", "Mx", "r"], None, 1.0),
}


@pytest.mark.parametrize("model", sorted(SESSIONS))
def test_session_under_valgrind_has_no_invalid_access_and_no_leak(model, native_dir, tmp_path):
    valgrind = shutil.which("valgrind")
    if valgrind is None:
        pytest.skip("valgrind not installed")
    session = compile_c(HERE / "session.c", tmp_path / "session")
    fmu = native_dir / f"{model}.fmu"
    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    zipfile.ZipFile(fmu).extractall(tmp_path / "x")
    outputs, inp, step = SESSIONS[model]
    lib = tmp_path / "x" / "binaries" / "linux64" / f"{model}.so"
    cmd = [
        valgrind,
        "--error-exitcode=99",
        "--leak-check=full",
        str(session),
        str(lib),
        md.guid,
        repr(step),
        "10",
    ]
    cmd += [",".join(str(vr[o]) for o in outputs), str(vr[inp]) if inp else "-1"]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-4000:]
    assert "ERROR SUMMARY: 0 errors" in proc.stderr
    assert "All heap blocks were freed" in proc.stderr or "definitely lost: 0 bytes" in proc.stderr
    assert all(math.isfinite(float(x)) for x in proc.stdout.strip().split(","))


# EnvironmentTorques has C files of its own beside the common ones (its <SourceFiles> lists them)
OWN_SOURCES = ["LorentzTorque", pytest.param("EnvironmentTorques", marks=pytest.mark.slow)]


@pytest.mark.parametrize("model", OWN_SOURCES)
def test_a_copy_compiled_from_its_own_sources_runs_and_agrees(model, native_dir, tmp_path):
    if shutil.which("cmake") is None:
        pytest.skip("cmake not installed (fmpy.build.build_platform_binary needs it)")
    from fmpy.build import build_platform_binary

    native = native_dir / f"{model}.fmu"
    unzipped = tmp_path / "copy"
    zipfile.ZipFile(native).extractall(unzipped)
    so = unzipped / "binaries" / "linux64" / f"{model}.so"
    so.unlink()
    (tmp_path / "build").mkdir()
    build_platform_binary(unzipped, tmp_path / "build")
    assert so.is_file()
    rebuilt = tmp_path / f"{model}.fmu"
    with zipfile.ZipFile(rebuilt, "w") as z:
        for p in sorted(unzipped.rglob("*")):
            if p.is_file():
                z.write(p, p.relative_to(unzipped).as_posix())
    values, outputs, step = CASES[model]

    def run(fmu):
        with FmuInstance(fmu, "t") as u:
            u.initialize(0.0, values=values)
            rows = [u.get(outputs)]
            for k in range(20):
                assert u.do_step(k * step, step) == OK
                rows.append(u.get(outputs))
        return np.array(rows)

    a, b = run(rebuilt), run(native)
    assert (np.abs(a - b) <= HOST_REL_TOL * np.abs(b).max(axis=0)).all()
