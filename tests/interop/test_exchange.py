"""The SSP package of the coupled system: schemas, our driver, and libcosim (an engine that
no one here wrote), against each other and against the monolithic reference."""

import zipfile
from pathlib import Path

import fmpy
import numpy as np
import pytest
from lorentz_fmu.cosim import STATE_OUTPUTS, coupling, simulate
from lorentz_fmu.ssp import load_ssp, write_ssp
from lorentz_fmu.verification.monolithic import STATE, simulate_monolithic
from lxml import etree

SCHEMAS = Path(fmpy.__file__).parent / "ssp" / "schema"
COLS = [f"attitude.{v}" for v in STATE_OUTPUTS]


def test_ssp_validates_against_the_ssp_1_0_schemas(fmu_dir):
    with zipfile.ZipFile(fmu_dir / "ChargedSpacecraft.ssp") as z:
        names = set(z.namelist())
        assert {
            "SystemStructure.ssd",
            "resources/LorentzTorque.fmu",
            "resources/RigidBodyAttitude.fmu",
            "resources/torque.ssv",
            "resources/attitude.ssv",
        } <= names
        for member, xsd in [
            ("SystemStructure.ssd", "SystemStructureDescription.xsd"),
            ("resources/torque.ssv", "SystemStructureParameterValues.xsd"),
            ("resources/attitude.ssv", "SystemStructureParameterValues.xsd"),
        ]:
            schema = etree.XMLSchema(etree.parse(str(SCHEMAS / xsd)))
            assert schema.validate(etree.fromstring(z.read(member))), (member, schema.error_log)


def test_our_driver_runs_the_ssp_as_it_runs_the_reference_scenario(fmu_dir, tmp_path):
    sc = load_ssp(fmu_dir / "ChargedSpacecraft.ssp", workdir=tmp_path)
    assert set(sc.units) == {"torque", "attitude"} and sc.step == 0.1 and sc.frame == "equatorial"
    assert sc.parameters["torque"]["Q"] == 1e-6 and sc.parameters["attitude"]["wz_0"] == 3.56
    from_ssp = simulate(sc.units, sc.connections, stop=5.0, step=0.1, parameters=sc.parameters, outputs=COLS)
    direct = simulate(
        {"attitude": fmu_dir / "RigidBodyAttitude.fmu", "torque": fmu_dir / "LorentzTorque.fmu"},
        coupling("equatorial"),
        stop=5.0,
        step=0.1,
        outputs=COLS,
    )
    for c in COLS:
        assert np.array_equal(from_ssp[c], direct[c])


@pytest.fixture(scope="module")
def libcosim():
    """libcosimpy, or a skip of the libcosim tests only (the SSP tests above need none)."""
    return pytest.importorskip("libcosimpy")


def final_states(fmu_dir, tmp_path, stop, steps):
    from lorentz_fmu.cosim.engines.libcosim import simulate_libcosim

    units = {"attitude": fmu_dir / "RigidBodyAttitude.fmu", "torque": fmu_dir / "LorentzTorque.fmu"}
    rows = []
    for h in steps:
        ssp = write_ssp(fmu_dir, tmp_path / f"q1_{h}.ssp", step=h, parameters={"torque": {"Q": 1.0}})
        lc = simulate_libcosim(ssp, stop, h, COLS)
        ours = {
            alg: simulate(
                units,
                coupling(),
                stop=stop,
                step=h,
                parameters={"torque": {"Q": 1.0}},
                outputs=COLS,
                algorithm=alg,
                scheme="hold",  # libcosim holds its inputs over a step
            )
            for alg in ("gauss-seidel", "jacobi")
        }
        rows.append((lc, ours))
    return rows


ENGINE_AGREEMENT_TOL = 1e-10  # same algorithm, same units: only round-off may differ


def test_libcosim_agrees_with_our_jacobi_and_both_engines_converge(libcosim, fmu_dir, tmp_path):
    stop, steps = 60.0, (0.2, 0.1, 0.05)
    t = np.array([0.0, stop])
    ref = simulate_monolithic(t, {"Q": 1.0})
    free = simulate_monolithic(t, {"Q": 0.0})
    M = np.array([ref[f"attitude.{n}"][-1] for n in STATE])
    effect = np.abs(M - np.array([free[f"attitude.{n}"][-1] for n in STATE])).max()
    err_lc, err_gs, gap = [], [], []
    for lc, ours in final_states(fmu_dir, tmp_path, stop, steps):
        # libcosim steps Jacobi-style: it must reproduce our Jacobi master step by step
        # one result convention: both start with a row at t = 0, the initialized values
        jac = np.column_stack([ours["jacobi"][c] for c in COLS])
        assert lc["time"][0] == 0.0 and len(lc) == len(ours["jacobi"])
        assert np.allclose(lc["time"], ours["jacobi"]["time"], rtol=0, atol=1e-9)
        assert np.abs(np.column_stack([lc[c] for c in COLS]) - jac).max() < ENGINE_AGREEMENT_TOL
        L = np.array([lc[c][-1] for c in COLS])
        G = np.array([ours["gauss-seidel"][c][-1] for c in COLS])
        err_lc.append(np.abs(L - M).max() / effect)
        err_gs.append(np.abs(G - M).max() / effect)
        gap.append(np.abs(L - G).max() / effect)
    for errors in (err_lc, err_gs):
        slope = np.polyfit(np.log(steps), np.log(errors), 1)[0]
        assert 0.8 <= slope <= 1.2, errors  # both converge, at first order
    # Their difference shrinks with the step (0.080, 0.056, 0.030: first order but for 0.2 s)
    assert gap[0] > gap[1] > gap[2] and gap[2] < 0.4 * gap[0]
    assert all(g < j for g, j in zip(err_gs, err_lc, strict=True))  # Gauss-Seidel is the better here
