"""ChargedSpacecraftEnvironment.ssp (issue 13): the three units torque, environment and
attitude with one parameter set for all; against the SSP schemas, in our driver and the CLI,
and in libcosim (an engine no one here wrote)."""

import subprocess
import sys
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import fmpy
import numpy as np
import pytest
from lorentz_fmu.cosim import STATE_OUTPUTS, coupling, simulate
from lorentz_fmu.fmi import environment_torques as et
from lorentz_fmu.fmi import lorentz_torque as lt
from lorentz_fmu.fmi import rigid_body_attitude as rba
from lorentz_fmu.scenario import ScenarioError, apply_overrides, load
from lorentz_fmu.ssp import SHARED_SET, SSV, load_ssp, read_parameter_set, write_ssp
from lxml import etree

SSP = "ChargedSpacecraftEnvironment.ssp"
SCHEMAS = Path(fmpy.__file__).parent / "ssp" / "schema"
COLS = [f"attitude.{v}" for v in STATE_OUTPUTS] + ["environment.MX", "environment.MZ", "torque.MX"]
ENGINE_AGREEMENT_TOL = 1e-10  # 1, of each column's largest magnitude: same algorithm, round-off only


def params_of(table) -> set[str]:
    return {v.name for v in table if v.causality == "parameter"}


def test_the_package_validates_and_binds_one_set_to_every_unit(fmu_dir):
    with zipfile.ZipFile(fmu_dir / SSP) as z:
        for member, xsd in [
            ("SystemStructure.ssd", "SystemStructureDescription.xsd"),
            (SHARED_SET, "SystemStructureParameterValues.xsd"),
        ]:
            schema = etree.XMLSchema(etree.parse(str(SCHEMAS / xsd)))
            assert schema.validate(etree.fromstring(z.read(member))), (member, schema.error_log)
        ssd = ET.fromstring(z.read("SystemStructure.ssd"))
        names = [p.get("name") for p in ET.fromstring(z.read(SHARED_SET)).iter(f"{{{SSV}}}Parameter")]
        values = read_parameter_set(z.read(SHARED_SET))
    bindings = [b.get("source") for b in ssd.iter() if b.tag.endswith("ParameterBinding")]
    assert bindings == [SHARED_SET] * 3
    assert len(names) == len(set(names))  # each value once
    assert set(names) == params_of(lt.VARIABLES) | params_of(rba.VARIABLES) | params_of(et.VARIABLES)
    # the reference scenario's values, and the shared ones agree in every unit's table
    for table in (lt.VARIABLES, rba.VARIABLES, et.VARIABLES):
        for v in table:
            if v.causality == "parameter":
                assert values[v.name] == v.start, v.name


def test_a_shared_value_reaches_every_unit_that_has_it(fmu_dir, tmp_path):
    ssp = write_ssp(
        fmu_dir,
        tmp_path / "p.ssp",
        system="ChargedSpacecraftEnvironment",
        parameters={"environment": {"Iz": 13.0, "a": 7.0e6}, "torque": {"Q": 0.5}},
    )
    sc = load_ssp(ssp, workdir=tmp_path / "x")
    assert sc.parameters["attitude"]["Iz"] == sc.parameters["environment"]["Iz"] == 13.0
    assert sc.parameters["torque"]["a"] == sc.parameters["environment"]["a"] == 7.0e6
    assert "Q" not in sc.parameters["environment"] and "a" not in sc.parameters["attitude"]
    # and the units use them: the attitude's H_Z at t = 0 is Iz wz_0 (q0 = identity), the
    # torque's orbit radius the conic's a (1 - e^2) / (1 + e cos f0)
    res = simulate(
        sc.units,
        sc.connections,
        stop=0.1,
        step=0.1,
        parameters=sc.parameters,
        outputs=["attitude.HZ", "torque.r"],
    )
    assert res["attitude.HZ"][0] == pytest.approx(13.0 * sc.parameters["attitude"]["wz_0"], rel=1e-15)
    e, f0 = sc.parameters["torque"]["e"], sc.parameters["torque"]["f0"]
    assert res["torque.r"][0] == pytest.approx(7.0e6 * (1 - e * e) / (1 + e * np.cos(f0)), rel=1e-12)


def test_units_disagreeing_about_a_shared_value_are_refused(fmu_dir, tmp_path):
    with pytest.raises(
        ValueError, match=r"parameter a is shared: torque gives 7000000.0, environment gives 8000000.0"
    ):
        write_ssp(
            fmu_dir,
            tmp_path / "p.ssp",
            system="ChargedSpacecraftEnvironment",
            parameters={"torque": {"a": 7.0e6}, "environment": {"a": 8.0e6}},
        )


def test_a_name_no_unit_has_is_refused_naming_the_units(fmu_dir, tmp_path):
    src = fmu_dir / SSP
    dst = tmp_path / "bad.ssp"
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w") as zout:
        for info in zin.infolist():
            data = zin.read(info.filename)
            if info.filename == SHARED_SET:
                data = data.replace(b'name="k_eddy"', b'name="k_edy"')
            zout.writestr(info, data)
    with pytest.raises(
        ScenarioError,
        match=r"RigidBodyAttitude.fmu, LorentzTorque.fmu, EnvironmentTorques.fmu have no parameter 'k_edy'",
    ):
        load_ssp(dst, workdir=tmp_path / "x")


def test_libcosim_runs_the_package_as_our_jacobi_master(fmu_dir, tmp_path):
    pytest.importorskip("libcosimpy")
    from lorentz_fmu.cosim.engines.libcosim import simulate_libcosim

    stop, step = 20.0, 0.1
    lc = simulate_libcosim(fmu_dir / SSP, stop, step, COLS)
    sc = load_ssp(fmu_dir / SSP, workdir=tmp_path / "x")
    ours = simulate(
        sc.units,
        sc.connections,
        stop=stop,
        step=step,
        parameters=sc.parameters,
        outputs=COLS,
        algorithm="jacobi",
        scheme="hold",  # libcosim holds its inputs over a step
    )
    assert len(lc) == len(ours) == round(stop / step) + 1
    for c in COLS:
        scale = np.abs(ours[c]).max()
        assert scale > 0.0 and np.abs(lc[c] - ours[c]).max() <= ENGINE_AGREEMENT_TOL * scale, c
    # the environment torque acted on the body: the spin rate changed by more than round-off
    assert abs(lc["attitude.wz"][-1] - lc["attitude.wz"][0]) > 1e-9


def test_lorentz_fmu_simulate_runs_the_package(fmu_dir, tmp_path):
    out = tmp_path / "r.csv"
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "lorentz_fmu.cli",
            "simulate",
            str(fmu_dir / SSP),
            "--stop",
            "1",
            "--out",
            str(out),
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    header = out.read_text().splitlines()[0]
    assert '"environment.MX"' in header and '"torque.MX"' in header and '"attitude.wz"' in header
    assert len(out.read_text().splitlines()) == 1 + 11  # header, t = 0 and ten steps of 0.1 s


def test_a_value_set_for_one_unit_of_the_shared_set_reaches_the_others(fmu_dir, tmp_path):
    sc = apply_overrides(
        load_ssp(fmu_dir / SSP, workdir=tmp_path / "x"), sets=["torque.a=7.1e6", "attitude.Iz=12.0"]
    )
    assert sc.parameters["torque"]["a"] == sc.parameters["environment"]["a"] == 7.1e6
    assert sc.parameters["attitude"]["Iz"] == sc.parameters["environment"]["Iz"] == 12.0
    assert "a" not in sc.parameters["attitude"] and "Iz" not in sc.parameters["torque"]
    # the same through --ssv: a component's file, its shared values to every unit that has them
    ssv = tmp_path / "e.ssv"
    ssv.write_text(
        f'<ssv:ParameterSet xmlns:ssv="{SSV}" version="1.0" name="e"><ssv:Parameters>'
        '<ssv:Parameter name="h"><ssv:Real value="2.0"/></ssv:Parameter>'
        '<ssv:Parameter name="k_eddy"><ssv:Real value="0.0"/></ssv:Parameter>'
        "</ssv:Parameters></ssv:ParameterSet>"
    )
    sc = load_ssp(fmu_dir / SSP, {"environment": ssv}, workdir=tmp_path / "y")
    assert sc.parameters["environment"]["h"] == sc.parameters["torque"]["h"] == 2.0
    assert sc.parameters["environment"]["k_eddy"] == 0.0 and "k_eddy" not in sc.parameters["torque"]


def test_a_toml_scenario_with_an_environment_unit_couples_it_to_the_second_port(fmu_dir, tmp_path):
    toml = tmp_path / "three.toml"
    toml.write_text(
        '[simulation]\nstop = 1.0\nstep = 0.5\noutputs = ["environment.MX", "attitude.wz"]\n'
        '[units.attitude]\nfmu = "RigidBodyAttitude"\n'
        '[units.torque]\nfmu = "LorentzTorque"\n'
        '[units.environment]\nfmu = "EnvironmentTorques"\n'
    )
    sc = load(toml, build_dir=fmu_dir)
    assert sc.connections == coupling(environment="environment")
    targets = {c.target for c in sc.connections}
    assert {"attitude.MX", "attitude.MX2", "environment.q1", "torque.q1"} <= targets
    res = simulate(**sc.run_kwargs())
    assert (res["environment.MX"] != 0.0).any()
