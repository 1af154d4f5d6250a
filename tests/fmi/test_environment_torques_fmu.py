"""EnvironmentTorques.fmu through fmpy: a valid FMU, LorentzTorque's shared parameters
declared identically, outputs equal to the physics pipeline, the switches, bad inputs."""

import math
import xml.etree.ElementTree as ET
import zipfile

import numpy as np
import pytest
from fmpy.validation import validate_fmu
from lorentz_fmu.cosim.instance import DISCARD, OK, FmuInstance
from lorentz_fmu.fmi import environment_torques as et
from lorentz_fmu.physics.environment_unit import OUTPUTS, EnvironmentUnitModel, environment_parameters

INPUTS = ("q1", "q2", "q3", "q4", "wx", "wy", "wz")
PLUMBING_REL_TOL = 1e-12  # 1: the FMU and the pipeline run the same physics: only plumbing differs
rng = np.random.default_rng(130)


@pytest.fixture(scope="module")
def environment_fmu(fmu_dir):
    return fmu_dir / "EnvironmentTorques.fmu"


def scalar_variables(path):
    with zipfile.ZipFile(path) as z:
        root = ET.fromstring(z.read("modelDescription.xml"))
    return {sv.get("name"): sv for sv in root.iter("ScalarVariable")}


def test_fmpy_validate_finds_no_problems(environment_fmu):
    assert validate_fmu(str(environment_fmu)) == []


def test_shared_parameters_are_declared_exactly_as_lorentz_torques(environment_fmu, torque_fmu):
    # the SSP binds one value to both units: type, unit, start, range and description the same
    mine, theirs = scalar_variables(environment_fmu), scalar_variables(torque_fmu)
    shared = [n for n in mine if n in theirs and mine[n].get("causality") != "output"]
    assert set(shared) >= {"a", "e", "inc", "raan", "argp", "f0", "mu", "beta_m", "eta_m0", "B0"}
    assert set(shared) >= {"omega_earth", "jd0", "field_model", "nmax", "orbit_model", "d", "h", *INPUTS}
    for n in shared:
        a, b = mine[n], theirs[n]
        assert (a.get("causality"), a.get("variability"), a.get("description")) == (
            b.get("causality"),
            b.get("variability"),
            b.get("description"),
        ), n
        assert (a[0].tag, a[0].attrib) == (b[0].tag, b[0].attrib), n
    # value references are the table's order (wip-envc's C build and the SSP rely on it)
    order = sorted(mine.values(), key=lambda sv: int(sv.get("valueReference")))
    assert [sv.get("name") for sv in order] == [v.name for v in et.VARIABLES]


def read(unit):
    return dict(zip(OUTPUTS, unit.get(list(OUTPUTS)), strict=True))


def assert_same(got: dict, expected: dict):
    # per output group (a torque vector, the Sun, rho): relative to the group's size
    groups = [[f"M{k}{a}" for a in "XYZ"] for k in ("gg", "mag", "eddy", "aero", "srp", "")]
    groups += [["Mx", "My", "Mz"], ["sunX", "sunY", "sunZ"], ["rho"], ["illumination"]]
    for g in groups:
        e = np.array([expected[k] for k in g])
        x = np.array([got[k] for k in g])
        assert np.linalg.norm(x - e) <= PLUMBING_REL_TOL * max(np.linalg.norm(e), 1e-300), g


def test_outputs_equal_the_physics_pipeline_over_a_run(environment_fmu):
    values = {"jd0": 2461387.5, "m_res_x": 0.02, "cp_y": -0.01}  # an epoch with a shadow pass
    model = EnvironmentUnitModel(environment_parameters(values))
    with FmuInstance(environment_fmu, "environment") as u:
        u.initialize(0.0, values=values)
        t, lit = 0.0, set()
        for _ in range(12):
            q = rng.normal(size=4)
            w = (rng.normal() * 0.1, rng.normal() * 0.1, 3.56)
            u.set(dict(zip(INPUTS, [*q, *w], strict=True)))
            got = read(u)  # direct feedthrough: no doStep needed
            assert_same(got, model.outputs(t, tuple(q), w))
            lit.add(got["illumination"])
            assert u.do_step(t, 500.0) == OK
            t += 500.0
            assert_same(read(u), model.outputs(t, tuple(q), w))  # after doStep: at t + h
    assert lit == {0.0, 1.0}


def test_a_switch_zeroes_its_torque_only(environment_fmu):
    q, w = (0.1, -0.3, 0.2, 0.9), (0.01, 0.02, 3.56)
    with FmuInstance(environment_fmu, "all") as u:
        u.initialize(0.0)
        u.set(dict(zip(INPUTS, [*q, *w], strict=True)))
        full = read(u)
    with FmuInstance(environment_fmu, "no eddy") as u:
        switches = [n for n, v in u.variables.items() if v.type == "Boolean"]
        assert switches == [
            "gravity_gradient",
            "residual_dipole",
            "eddy_current",
            "aerodynamic",
            "solar_pressure",
        ]
        assert all(u.variables[n].start in (True, "true") for n in switches)  # on by default
        u.initialize(0.0, values={"eddy_current": False})
        u.set(dict(zip(INPUTS, [*q, *w], strict=True)))
        part = read(u)
    assert all(part[f"Meddy{a}"] == 0.0 != full[f"Meddy{a}"] for a in "XYZ")
    for k in ("gg", "mag", "aero", "srp"):
        assert all(part[f"M{k}{a}"] == full[f"M{k}{a}"] for a in "XYZ")
    # the eddy torque is the largest of the budget (issue 13: of order 1e-5 N.m)
    eddy = math.hypot(*(full[f"Meddy{a}"] for a in "XYZ"))
    assert 1e-6 < eddy < 1e-4


@pytest.mark.parametrize(
    ("q", "w", "text"),
    [((0, 0, 0, 0), (0, 0, 1), "norm 0.0"), ((0, 0, 0, 1), (0, math.nan, 1), "body rates")],
)
def test_bad_inputs_discard_the_step_and_keep_the_last_values(environment_fmu, q, w, text):
    with FmuInstance(environment_fmu, "environment") as u:
        u.initialize(0.0)
        u.set(dict(zip(INPUTS, [0, 0, 0, 1, 0.1, 0.2, 3.0], strict=True)))
        good = read(u)
        assert u.do_step(0.0, 1.0) == OK
        u.set(dict(zip(INPUTS, [*q, *w], strict=True)))
        values = read(u)
        assert all(math.isfinite(x) for x in values.values())
        assert values["MeddyX"] == good["MeddyX"] != 0.0
        assert u.do_step(1.0, 1.0) == DISCARD
        reasons = [m.message for m in u.messages if m.status == DISCARD]
        assert reasons and text in reasons[-1] and "t = 1.0 s" in reasons[-1]


def test_a_rolled_back_step_is_redone_identically(environment_fmu):
    with FmuInstance(environment_fmu, "environment") as u:
        u.initialize(0.0, values={"aerodynamic": False})
        u.set(dict(zip(INPUTS, [0.2, 0.1, -0.3, 0.9, 0.01, 0.02, 3.56], strict=True)))
        assert u.do_step(0.0, 10.0) == OK
        state = u.get_state()
        assert u.do_step(10.0, 10.0) == OK
        after = read(u)
        u.set_state(state)
        assert read(u)["MggX"] != after["MggX"]  # back at t = 10 s
        assert u.do_step(10.0, 10.0) == OK
        assert read(u) == after
        assert after["MaeroX"] == 0.0  # the switch survived the state
        u.free_state(state)
