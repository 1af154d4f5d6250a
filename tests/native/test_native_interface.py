"""The native units' modelDescription against the pythonfmu build's, fmpy's validator,
and the FMI 2.0 behaviour on bad calls: the state machine, value references and types,
parameter checks with the Python units' messages, doStep's checks, FMU states."""

import ctypes
import math
import xml.etree.ElementTree as ET
import zipfile

import pytest
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu
from lorentz_fmu.cosim.instance import DISCARD, ERROR, OK, FmuInstance
from lorentz_fmu.fmi import lorentz_torque as lt
from lorentz_fmu.fmi import rigid_body_attitude as rba
from lorentz_fmu.native_build import CS_VARIABLES

PAIRS = [
    ("LorentzTorque", "torque_fmu", "native_torque"),
    ("RigidBodyAttitude", "attitude_fmu", "native_attitude"),
]


def variables_xml(fmu) -> list[str]:
    """ModelVariables, UnitDefinitions and ModelStructure as canonical text."""
    root = ET.fromstring(zipfile.ZipFile(fmu).read("modelDescription.xml"))
    return [
        ET.canonicalize(ET.tostring(root.find(tag)))
        for tag in ("UnitDefinitions", "ModelVariables", "ModelStructure")
    ]


@pytest.mark.parametrize(("model", "py_fixture", "native_fixture"), PAIRS)
def test_variables_are_those_of_the_python_build(model, py_fixture, native_fixture, request):
    py, native = request.getfixturevalue(py_fixture), request.getfixturevalue(native_fixture)
    assert variables_xml(native) == variables_xml(py)
    md_py, md = read_model_description(str(py)), read_model_description(str(native))
    assert md.defaultExperiment.stopTime == md_py.defaultExperiment.stopTime
    assert md.coSimulation.modelIdentifier == model


@pytest.mark.parametrize("name", ["LorentzTorque", "RigidBodyAttitude", "ChargedSpacecraft"])
def test_exchange_grade_model_description_and_validator(name, native_dir):
    fmu = native_dir / f"{name}.fmu"
    assert validate_fmu(str(fmu)) == []
    md = read_model_description(str(fmu))
    cs = md.coSimulation
    assert not cs.needsExecutionTool
    assert cs.canGetAndSetFMUstate and cs.canSerializeFMUstate
    names = set(zipfile.ZipFile(fmu).namelist())
    assert f"binaries/linux64/{name}.so" in names
    assert not any(n.endswith(".py") for n in names)  # no Python inside
    sources = md.buildConfigurations[0].sourceFileSets[0].sourceFiles
    assert sources and all(f"sources/{f}" in names for f in sources)


def test_charged_spacecraft_has_both_units_parameters_and_outputs(native_spacecraft):
    md = read_model_description(str(native_spacecraft))
    got = {v.name: (v.causality, v.start, v.unit) for v in md.modelVariables}
    # the torque unit's charge-control variables (issue 14) are not the pair's: no charge input
    assert not set(got) & set(lt.CHARGE_CONTROL_VARIABLES)
    torque_vars = [v for v in lt.VARIABLES if v.name not in lt.CHARGE_CONTROL_VARIABLES]
    want_params = [v for v in (*torque_vars, *rba.VARIABLES) if v.causality == "parameter"]
    want_outputs = [v for v in (*rba.VARIABLES, *torque_vars) if v.causality == "output"]
    for v in (*want_params, *want_outputs):
        assert got[v.name][0] == v.causality, v.name
        assert got[v.name][2] == (v.unit if v.type == "Real" else None), v.name
    assert [v.name for v in md.modelVariables] == [v.name for v in CS_VARIABLES]
    assert not [v for v in md.modelVariables if v.causality == "input"]


# --- bad calls -------------------------------------------------------------------------------


def messages(u: FmuInstance, status: int) -> list[str]:
    return [m.message for m in u.messages if m.status == status]


def raw(u: FmuInstance, fn: str, *args) -> int:
    return getattr(u.slave.dll, fn)(u.component, *args)


def test_state_machine_is_enforced(native_torque):
    with FmuInstance(native_torque, "t") as u:
        assert raw(u, "fmi2DoStep", 0.0, 1.0, 1) == ERROR  # before initialization
        assert raw(u, "fmi2EnterInitializationMode") == OK
        assert raw(u, "fmi2EnterInitializationMode") == ERROR  # twice
        assert raw(u, "fmi2SetupExperiment", 0, 0.0, 0.0, 0, 0.0) == ERROR  # too late
        assert raw(u, "fmi2ExitInitializationMode") == OK
        assert raw(u, "fmi2DoStep", 0.0, 1.0, 1) == OK
        assert raw(u, "fmi2Terminate") == OK
        assert raw(u, "fmi2Terminate") == ERROR
        assert raw(u, "fmi2DoStep", 1.0, 1.0, 1) == ERROR  # after terminate
        errors = messages(u, ERROR)
        assert len(errors) == 5 and all("must not be called in state" in m for m in errors)
        u._terminated = True


def test_wrong_guid_gives_no_instance_and_a_message(native_torque, tmp_path):
    from fmpy import extract
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(str(native_torque))
    logged = []
    slave = FMU2Slave(
        guid="{00000000-0000-0000-0000-000000000000}",
        unzipDirectory=extract(str(native_torque), str(tmp_path / "x")),
        modelIdentifier=md.coSimulation.modelIdentifier,
        instanceName="g",
        fmiCallLogger=None,
    )
    from fmpy.fmi1 import calloc, free
    from fmpy.fmi2 import (
        fmi2CallbackAllocateMemoryTYPE,
        fmi2CallbackFreeMemoryTYPE,
        fmi2CallbackFunctions,
        fmi2CallbackLoggerTYPE,
    )

    cb = fmi2CallbackFunctions()
    cb.logger = fmi2CallbackLoggerTYPE(lambda c, n, s, cat, msg: logged.append(msg.decode()))
    cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    with pytest.raises(Exception, match="Failed to instantiate"):
        slave.instantiate(callbacks=cb)
    assert any("GUID" in m and md.guid in m for m in logged)


def test_value_references_and_types_are_checked(native_torque):
    with FmuInstance(native_torque, "t") as u:
        u.initialize(0.0)
        buf = (ctypes.c_double * 1)()
        ibuf = (ctypes.c_int * 1)()
        vr = lambda n: (ctypes.c_uint * 1)(n)  # noqa: E731
        assert raw(u, "fmi2GetReal", vr(99999), 1, buf) == ERROR
        assert raw(u, "fmi2GetReal", vr(u.vr("torque_model")), 1, buf) == ERROR  # an Integer
        assert raw(u, "fmi2GetInteger", vr(u.vr("Mx")), 1, ibuf) == ERROR  # a Real
        buf[0] = 1.0
        assert raw(u, "fmi2SetReal", vr(u.vr("Mx")), 1, buf) == ERROR  # an output
        assert raw(u, "fmi2SetReal", vr(u.vr("Q")), 1, buf) == ERROR  # a fixed parameter, after init
        assert raw(u, "fmi2GetBoolean", vr(0), 1, ibuf) == ERROR
        errors = messages(u, ERROR)
        assert "unknown value reference 99999" in errors[0]
        assert "torque_model" in errors[1] and "Integer" in errors[1]
        assert "Mx" in errors[3] and "output" in errors[3]
        assert "parameter Q" in errors[4] and "fixed" in errors[4]
        # the unit carries on unharmed
        assert u.get(["Q"]) == [lt.VARIABLES[7].start]
        assert u.do_step(0.0, 1.0) == OK


PY_CHECKS = {"LorentzTorque": lt, "RigidBodyAttitude": rba}
BAD = {
    "LorentzTorque": [
        {"e": 1.0},
        {"a": 6.0e6, "Q": math.nan},
        {"a": 7.0e6, "e": 0.5},
        {"torque_model": 3},
        {"mu": -1.0, "inc": 4.0, "d": -math.inf},
    ],
    "RigidBodyAttitude": [
        {"Ix": -1.0},
        {"rtol": 0.0},
        {"Ix": 1.0, "Iy": 1.0, "Iz": 3.0},
        {"q1_0": 0.0, "q2_0": 0.0, "q3_0": 0.0, "q4_0": 0.0},
        {"max_steps": 0, "atol": 1e-300},
        {"q1_0": math.nan, "wx_0": 1e-5},
    ],
}


@pytest.mark.parametrize("model", sorted(BAD))
def test_bad_parameters_give_the_python_units_messages(model, native_dir):
    mod = PY_CHECKS[model]
    defaults = {v.name: v.start for v in mod.VARIABLES if v.causality == "parameter"}
    for bad in BAD[model]:
        with FmuInstance(native_dir / f"{model}.fmu", "u") as u:
            with pytest.raises(FMICallException) as exc:
                u.initialize(0.0, values=bad)
            assert exc.value.status == ERROR
            assert messages(u, ERROR) == mod.parameter_errors({**defaults, **bad}), bad


def test_do_step_checks_its_arguments(native_attitude):
    with FmuInstance(native_attitude, "a") as u:
        u.initialize(0.0)
        assert u.do_step(0.0, math.nan) == ERROR
        assert u.do_step(0.0, -1.0) == ERROR
        assert u.do_step(math.inf, 1.0) == ERROR
        assert u.do_step(0.0, 1.0) == OK
        assert u.do_step(100.0, 1.0) == ERROR  # the unit is at t = 1
        assert u.do_step(1.0 + 1e-14, 1.0) == OK  # the master's round-off is not a mismatch
        assert "the unit is at t = 1.0 s" in messages(u, ERROR)[-1]
        before = u.get(["q1", "wz"])
        u.set({"MX": math.nan})
        assert u.do_step(2.0, 1.0) == DISCARD
        assert "'MX': nan" in messages(u, DISCARD)[-1]
        assert u.get(["q1", "wz"]) == before  # the state is unchanged


def test_torque_unit_discards_non_finite_results_and_keeps_outputs(native_torque):
    with FmuInstance(native_torque, "t") as u:
        u.initialize(0.0, values={"Q": 1e300, "B0": 1e308})
        u.set({"wz": 3.0})
        assert u.do_step(0.0, 1.0) == DISCARD
        assert "non-finite" in messages(u, DISCARD)[-1]
        m = u.get(["Mx", "MX", "B", "BX"])
        assert all(math.isfinite(x) for x in m)
    with FmuInstance(native_torque, "t") as u:
        u.initialize(0.0, values={"Q": 1.0})
        u.set({"wz": 3.0})
        good = u.get(["Mx", "My", "Mz"])
        u.set({"q1": math.nan})
        assert u.get(["Mx", "My", "Mz"]) == good  # last valid values, never NaN
        assert u.do_step(0.0, 1.0) == DISCARD
        assert "input quaternion" in messages(u, DISCARD)[-1]


# --- FMU states ------------------------------------------------------------------------------


def test_state_roll_back_and_serialize_reproduce_the_step(native_attitude):
    outs = ["q1", "q2", "q3", "q4", "wx", "wy", "wz"]
    with FmuInstance(native_attitude, "a") as u:
        u.initialize(0.0, values={"MX": 1e-2})
        assert u.do_step(0.0, 0.5) == OK
        state = u.slave.getFMUstate()
        blob = u.slave.serializeFMUstate(state)
        assert u.do_step(0.5, 0.5) == OK
        first = u.get(outs)
        u.slave.setFMUstate(state)
        assert u.do_step(0.5, 0.5) == OK
        assert u.get(outs) == first
        again = u.slave.deSerializeFMUstate(blob)
        u.slave.setFMUstate(again)
        assert u.do_step(0.5, 0.5) == OK
        assert u.get(outs) == first
        reuse = ctypes.c_void_p(state.value)  # the reuse-pointer form
        assert u.slave.dll.fmi2GetFMUstate(u.component, ctypes.byref(reuse)) == OK
        assert reuse.value == state.value
        u.slave.freeFMUstate(state)
        u.slave.freeFMUstate(again)


def test_bad_states_are_refused_before_anything_is_applied(native_attitude, native_torque):
    with FmuInstance(native_torque, "t") as other:
        other.initialize(0.0)
        foreign = other.slave.serializeFMUstate(other.slave.getFMUstate())
    with FmuInstance(native_attitude, "a") as u:
        u.initialize(0.0)
        assert u.do_step(0.0, 1.0) == OK
        blob = bytes(u.slave.serializeFMUstate(u.slave.getFMUstate()))
        before = u.get(["q1", "wz"])
        damaged = bytearray(blob)
        damaged[200] ^= 0xFF
        for bad in (foreign, blob[:-8], b"\0" * len(blob), bytes(damaged)):
            with pytest.raises(FMICallException):
                u.slave.deSerializeFMUstate(bad)
        with FmuInstance(native_torque, "t2") as other:
            other.initialize(0.0)
            st = other.slave.getFMUstate()
            with pytest.raises(FMICallException):
                u.slave.setFMUstate(st)
            other.slave.freeFMUstate(st)
        reasons = messages(u, ERROR)
        assert "belongs to a LorentzTorque unit" in reasons[0]
        assert u.get(["q1", "wz"]) == before
        assert u.do_step(1.0, 1.0) == OK
