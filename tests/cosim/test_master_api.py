"""The public API (lorentz_fmu.api) and the one result convention: a row at the start time
and instance.variable columns, for the driver, the monolithic reference and libcosim."""

import math
import shutil
import tempfile
from pathlib import Path

import numpy as np
import pytest
from lorentz_fmu import api
from lorentz_fmu.cosim import STATE_OUTPUTS, coupling
from lorentz_fmu.cosim import simulate as master_simulate
from lorentz_fmu.physics.reference import AttitudeParameters
from lorentz_fmu.scenario import ScenarioError
from lorentz_fmu.verification.monolithic import STATE, simulate_monolithic

ROOT = Path(__file__).resolve().parents[2]
SCENARIO = ROOT / "examples" / "reference_spinner.toml"
STATE_COLS = [f"attitude.{v}" for v in STATE_OUTPUTS]
START = AttitudeParameters()  # the reference spinner's initial state, as the FMU's start values
# q and w at the start time are the start values themselves (q normalized): only the
# round-off of one normalization may differ
START_TOL = 1e-15  # 1 (quaternion) and rad/s, relative to the largest component


def start_state() -> np.ndarray:
    q = np.array([START.q1_0, START.q2_0, START.q3_0, START.q4_0])
    return np.concatenate([q / np.linalg.norm(q), [START.wx_0, START.wy_0, START.wz_0]])


@pytest.fixture
def units(torque_fmu, attitude_fmu):
    return {"attitude": attitude_fmu, "torque": torque_fmu}


def as_rows(result: np.ndarray) -> np.ndarray:
    return np.asarray(result.tolist())


def test_api_simulate_is_the_master_with_fmpy_keywords(units):
    got = api.simulate(
        units,
        start_time=1.0,
        stop_time=3.0,
        step_size=0.25,
        start_values={"torque.Q": 2.0, "attitude.wz_0": 1.5},
        output=["attitude.wz", "torque.MX"],
    )
    want = master_simulate(
        units,
        coupling(),  # the default connections
        start=1.0,
        stop=3.0,
        step=0.25,
        parameters={"torque": {"Q": 2.0}, "attitude": {"wz_0": 1.5}},
        outputs=["attitude.wz", "torque.MX"],
    )
    assert got.dtype.names == ("time", "attitude.wz", "torque.MX")
    assert np.array_equal(as_rows(got), as_rows(want))
    assert got["time"][0] == 1.0 and got["attitude.wz"][0] == 1.5  # the start row: the start value
    # the charge reached the torque unit: the torque scales with Q (eq. of MODEL.md: M ∝ Q)
    half = api.simulate(
        units,
        stop_time=1.25,
        step_size=0.25,
        start_time=1.0,
        start_values={"torque.Q": 1.0, "attitude.wz_0": 1.5},
        output=["torque.MX"],
    )
    assert got["torque.MX"][0] == pytest.approx(2.0 * half["torque.MX"][0], rel=1e-12)


@pytest.mark.parametrize(
    ("start_values", "text"),
    [
        ({"Q": 1.0}, "'Q' is not of the form instance.variable"),
        ({"torq.Q": 1.0}, "unknown instance 'torq'"),
        ({".Q": 1.0}, "instance.variable"),
    ],
)
def test_api_simulate_names_a_bad_start_value_key(units, start_values, text):
    with pytest.raises(ValueError, match=text):
        api.simulate(units, stop_time=1.0, step_size=0.1, start_values=start_values)


def test_api_arguments_are_keyword_only(units):
    with pytest.raises(TypeError):
        api.simulate(units, coupling(), 1.0, 0.1)  # type: ignore[misc]


def test_run_scenario_is_the_scenario_file_in_one_call(fmu_dir):
    got = api.run_scenario(
        SCENARIO, stop_time=2.0, step_size=0.5, start_values={"torque.Q": 0.5}, build_dir=fmu_dir
    )
    # the same run spelled out: the file's parameters with Q replaced
    sc = api.open_scenario(SCENARIO, build_dir=fmu_dir)
    params = {f"{u}.{k}": v for u, table in sc.parameters.items() for k, v in table.items()}
    want = api.simulate(
        sc.units,
        sc.connections,
        stop_time=2.0,
        step_size=0.5,
        start_values={**params, "torque.Q": 0.5},
        output=sc.outputs or None,
        algorithm=sc.algorithm,
        scheme=sc.scheme,
    )
    assert got.dtype.names == want.dtype.names and len(got) == 5
    assert np.array_equal(as_rows(got), as_rows(want))


def test_run_scenario_runs_an_ssp_package_and_removes_its_folder(fmu_dir, monkeypatch, tmp_path):
    ssp = fmu_dir / "ChargedSpacecraft.ssp"
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    got = api.run_scenario(ssp, stop_time=1.0, step_size=0.1)
    assert list(tmp_path.iterdir()) == []  # the extracted FMUs went with the run
    units = {"attitude": fmu_dir / "RigidBodyAttitude.fmu", "torque": fmu_dir / "LorentzTorque.fmu"}
    sc = api.open_scenario(ssp)
    try:
        params = {f"{u}.{k}": v for u, table in sc.parameters.items() for k, v in table.items()}
        order = {n: units[n] for n in sc.units}  # the package's instance order
        want = api.simulate(
            order,
            sc.connections,
            stop_time=1.0,
            step_size=0.1,
            start_values=params,
            scheme=sc.scheme,
            algorithm=sc.algorithm,
            output=list(got.dtype.names[1:]),
        )
    finally:
        sc.resources.cleanup()
    assert np.array_equal(as_rows(got), as_rows(want))


@pytest.mark.parametrize(
    ("kwargs", "text"),
    [
        ({"start_values": {"nope.Q": 1.0}}, "unknown instance 'nope'"),
        ({"start_values": {"torque.nope": 1.0}}, "has no variable 'nope'"),
        ({"step_size": -1.0}, "--step: step = -1.0 s must be positive"),
        ({"stop_time": math.inf}, "--stop"),
    ],
)
def test_run_scenario_refuses_bad_overrides_with_a_scenario_error(fmu_dir, kwargs, text):
    with pytest.raises(ScenarioError, match=text):
        api.run_scenario(SCENARIO, build_dir=fmu_dir, **kwargs)


def test_run_scenario_with_native_units_matches_the_python_pair(tmp_path, fmu_dir):
    if shutil.which("cc") is None and shutil.which("gcc") is None:
        pytest.skip("no C compiler")
    build = tmp_path / "build"
    shutil.copytree(fmu_dir, build)
    python = api.run_scenario(SCENARIO, stop_time=5.0, build_dir=build)
    native = api.run_scenario(SCENARIO, stop_time=5.0, build_dir=build, native=True)
    assert (build / "native" / "LorentzTorque.fmu").is_file()
    assert native.dtype.names == python.dtype.names
    # same operations in the same order (tests/native/test_native_coupled.py): bit for bit
    assert np.array_equal(as_rows(native), as_rows(python))


# --- one result convention -------------------------------------------------------------
def test_the_driver_starts_with_a_row_at_the_start_time_holding_the_start_values(units):
    res = api.simulate(units, start_time=2.0, stop_time=2.3, step_size=0.1, output=STATE_COLS)
    assert res.dtype.names == ("time", *STATE_COLS)
    assert np.allclose(res["time"], [2.0, 2.1, 2.2, 2.3], rtol=0, atol=1e-12)
    first = np.array([res[c][0] for c in STATE_COLS])
    assert np.abs(first - start_state()).max() <= START_TOL * np.abs(start_state()).max()


def test_the_monolithic_reference_names_its_columns_like_the_driver():
    t = np.array([0.0, 1.0, 2.0])
    mono = simulate_monolithic(t, {"Q": 0.0})
    assert mono.dtype.names == ("time", *STATE_COLS)
    assert np.array_equal(mono["time"], t)  # a row at the start time
    first = np.array([mono[c][0] for c in STATE_COLS])
    assert np.abs(first - start_state()).max() <= START_TOL * np.abs(start_state()).max()
    other = simulate_monolithic(t, {"Q": 0.0}, instance="sat")
    assert other.dtype.names == ("time", *(f"sat.{n}" for n in STATE))
    assert np.array_equal(as_rows(other), as_rows(mono))


def test_the_libcosim_adapter_starts_with_the_initialized_row(fmu_dir, units):
    pytest.importorskip("libcosimpy")
    from lorentz_fmu.cosim.engines.libcosim import simulate_libcosim

    cols = ["attitude.wz", "attitude.q4", "torque.MX", "torque.Mz"]
    lc = simulate_libcosim(fmu_dir / "ChargedSpacecraft.ssp", stop=0.5, step=0.1, outputs=cols)
    assert lc.dtype.names == ("time", *cols) and len(lc) == 6
    assert np.allclose(lc["time"], np.arange(6) * 0.1, rtol=0, atol=1e-12) and lc["time"][0] == 0.0
    assert lc["attitude.wz"][0] == START.wz_0
    # the torque of the start row is the torque unit's output for the initial state: the
    # driver's start row (another engine, the same initialization) has the same values
    sc = api.open_scenario(fmu_dir / "ChargedSpacecraft.ssp")
    try:
        params = {f"{u}.{k}": v for u, table in sc.parameters.items() for k, v in table.items()}
        ours = api.simulate(
            {n: units[n] for n in sc.units},
            sc.connections,
            stop_time=0.5,
            step_size=0.1,
            start_values=params,
            output=cols,
            algorithm="jacobi",
            scheme="hold",
        )
    finally:
        sc.resources.cleanup()
    for c in cols:
        assert lc[c][0] == pytest.approx(ours[c][0], rel=1e-12, abs=0.0), c
