"""Every FMI entry point of both pythonfmu units against the FMI 2.0 CS state machine and
argument rules: a bad call is refused with its reason logged, nothing of it is applied, and
the process survives whatever follows.

Statuses (pythonfmu 0.7.0 has no fmi2Error path; docs/robustness.md says why): doStep refusals
are fmi2Discard, every other refusal fmi2Fatal with the reason logged at fmi2Error. Each
probe runs in a child process, so a crash fails the test instead of the test run.
"""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
DISCARD, ERROR, FATAL, OK = 2, 3, 4, 0
UNITS = ("LorentzTorque", "RigidBodyAttitude")
# One output and one fixed Real parameter of each unit, by name (the modelDescription's).
OUTPUT = {"LorentzTorque": "Mx", "RigidBodyAttitude": "q1"}
PARAMETER = {"LorentzTorque": "a", "RigidBodyAttitude": "Ix"}


def probe(code: str, **paths: Path) -> dict:
    """Run ``code`` in a fresh interpreter with RawUnit importable and ``paths`` as variables;
    it ends by printing one JSON line, returned here. The child must exit 0."""
    preamble = f"import json, sys, math\nsys.path.insert(0, {str(HERE)!r})\nfrom raw_unit import *\n"
    preamble += "".join(f"{k} = {str(v)!r}\n" for k, v in paths.items())
    proc = subprocess.run(
        [sys.executable, "-c", preamble + textwrap.dedent(code)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    tail = f"{proc.stdout[-2000:]}\n{proc.stderr[-3000:]}"
    assert proc.returncode == 0, f"child exited {proc.returncode}\n{tail}"
    return json.loads(proc.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize("unit", UNITS)
def test_state_machine_refusals_follow_the_standard_table(fmu_dir, unit):
    r = probe(
        """
        u = RawUnit(fmu)
        out = {}
        out["doStep before initialization"] = (u.do_step(0.0, 1.0), u.last())
        u.setup(0.0)
        u.call("fmi2EnterInitializationMode")
        out["setupExperiment in initialization"] = (u.setup(0.0), u.last(ERROR))
        out["enterInitializationMode twice"] = (u.call("fmi2EnterInitializationMode"), u.last(ERROR))
        out["exitInitializationMode"] = (u.call("fmi2ExitInitializationMode"), "")
        out["exitInitializationMode twice"] = (u.call("fmi2ExitInitializationMode"), u.last(ERROR))
        out["doStep"] = (u.do_step(0.0, 1.0), "")
        out["terminate"] = (u.call("fmi2Terminate"), "")
        out["terminate twice"] = (u.call("fmi2Terminate"), u.last(ERROR))
        out["doStep after terminate"] = (u.do_step(1.0, 1.0), u.last())
        u.free()
        print(json.dumps(out))
        """,
        fmu=fmu_dir / f"{unit}.fmu",
    )
    assert r["exitInitializationMode"][0] == r["doStep"][0] == r["terminate"][0] == OK
    for call, status in [
        ("doStep before initialization", DISCARD),
        ("setupExperiment in initialization", FATAL),
        ("enterInitializationMode twice", FATAL),
        ("exitInitializationMode twice", FATAL),
        ("terminate twice", FATAL),
        ("doStep after terminate", DISCARD),
    ]:
        got, message = r[call]
        assert got == status, (call, r[call])
        assert "not allowed in state" in message, (call, message)


@pytest.mark.parametrize("unit", UNITS)
def test_bad_value_references_and_types_are_refused_and_change_nothing(fmu_dir, unit):
    r = probe(
        f"""
        u = RawUnit(fmu)
        u.initialize(0.0)
        out, par = u.vr["{OUTPUT[unit]}"], u.vr["{PARAMETER[unit]}"]
        before = u.get_real([out, par])[1]
        res = {{}}
        res["unknown getReal"] = (u.get_real([out, 99999])[0], u.last(ERROR))
        res["unknown setReal"] = (u.set_real([99999], [1.0]), u.last(ERROR))
        res["getInteger of a Real"] = (u.get_integer([out])[0], u.last(ERROR))
        res["setInteger of a Real"] = (u.set_integer([par], [1]), u.last(ERROR))
        res["setReal of an output"] = (u.set_real([out], [0.5]), u.last(ERROR))
        res["setReal of a fixed parameter after initialization"] = (u.set_real([par], [-1.0]), u.last(ERROR))
        res["after"] = u.get_real([out, par])[1]
        res["before"] = before
        # the instance still works after all these refusals
        res["doStep"] = u.do_step(0.0, 0.5)
        u.call("fmi2Terminate")
        u.free()
        print(json.dumps(res))
        """,
        fmu=fmu_dir / f"{unit}.fmu",
    )
    assert r["after"] == r["before"]
    assert r["doStep"] == OK
    texts = {
        "unknown getReal": "unknown value reference 99999",
        "unknown setReal": "unknown value reference 99999",
        "getInteger of a Real": "is not of type Integer",
        "setInteger of a Real": "is not of type Integer",
        "setReal of an output": "is an output; it cannot be set",
        "setReal of a fixed parameter after initialization": "fixed parameter",
    }
    for call, text in texts.items():
        status, message = r[call]
        assert status == FATAL and text in message, (call, r[call])


@pytest.mark.parametrize("unit", UNITS)
def test_bad_steps_and_communication_points_are_discarded_with_the_state_unchanged(fmu_dir, unit):
    r = probe(
        f"""
        u = RawUnit(fmu)
        u.initialize(0.0)
        out = u.vr["{OUTPUT[unit]}"]
        assert u.do_step(0.0, 2.0) == OK
        before = u.get_real([out])[1]
        res = {{}}
        for name, (t, h) in {{"nan step": (2.0, math.nan), "negative step": (2.0, -1.0),
                             "zero step": (2.0, 0.0), "inf time": (math.inf, 1.0),
                             "not the unit's time": (100.0, 1.0)}}.items():
            res[name] = (u.do_step(t, h), u.last(DISCARD))
        res["unchanged"] = u.get_real([out])[1] == before
        res["good step after"] = u.do_step(2.0, 1.0)
        print(json.dumps(res))
        """,
        fmu=fmu_dir / f"{unit}.fmu",
    )
    assert r["unchanged"] and r["good step after"] == OK
    for name, text in [
        ("nan step", "must be finite"),
        ("negative step", "must be positive"),
        ("zero step", "must be positive"),
        ("inf time", "must be finite"),
        ("not the unit's time", "is not the unit's time t = 2.0 s"),
    ]:
        assert r[name][0] == DISCARD and text in r[name][1], (name, r[name])


def test_a_state_of_the_other_unit_is_refused_before_anything_is_applied(torque_fmu, attitude_fmu):
    r = probe(
        """
        a, b = RawUnit(attitude, "attitude"), RawUnit(torque, "torque")
        a.initialize(0.0); b.initialize(0.0, {"Q": 1.0})
        assert a.do_step(0.0, 1.0) == OK
        before = a.get(["q1", "q2", "q3", "q4", "wx", "wy", "wz"])
        _, tstate = b.get_state()
        res = {"set": a.set_state(tstate), "message": a.last(ERROR)}
        res["unchanged"] = a.get(["q1", "q2", "q3", "q4", "wx", "wy", "wz"]) == before
        res["step"] = a.do_step(1.0, 1.0)
        b.free_state(tstate)
        print(json.dumps(res))
        """,
        torque=torque_fmu,
        attitude=attitude_fmu,
    )
    assert r["set"] == FATAL and "of unit kind 'LorentzTorque', not 'RigidBodyAttitude'" in r["message"]
    assert r["unchanged"] and r["step"] == OK


@pytest.mark.parametrize("unit", UNITS)
def test_serialized_states_are_validated_whole(fmu_dir, unit):
    r = probe(
        """
        u = RawUnit(fmu)
        u.initialize(0.0)
        assert u.do_step(0.0, 1.0) == OK
        _, s = u.get_state()
        _, good = u.serialize(s)
        state = json.loads(good)
        variants = {
            "truncated": good[: len(good) // 2],
            "garbage": bytes(range(256)),
            "a method name as a key": json.dumps({**state, "do_step": 0}).encode(),
            "a missing key": json.dumps({k: v for k, v in state.items() if k != "t"}).encode(),
            "a non-finite time": json.dumps({**state, "t": math.inf}).encode(),
            "a wrong type": json.dumps({**state, "t": "soon"}).encode(),
            "an unknown variable": json.dumps({**state, "vars": {**state["vars"], "zz": 1.0}}).encode(),
            "another format": json.dumps({**state, "format": 99}).encode(),
        }
        res = {}
        for name, data in variants.items():
            st, p = u.deserialize(data)
            res[name] = (st, u.set_state(p) if st == OK else st, u.last(ERROR))
            u.free_state(p)
        st, p = u.deserialize(good)
        res["good"] = (st, u.set_state(p))
        res["step"] = u.do_step(1.0, 1.0)
        print(json.dumps(res))
        """,
        fmu=fmu_dir / f"{unit}.fmu",
    )
    assert r["good"] == [OK, OK] and r["step"] == OK
    for name in (
        "truncated",
        "garbage",
        "a method name as a key",
        "a missing key",
        "a non-finite time",
        "a wrong type",
        "an unknown variable",
        "another format",
    ):
        deserialized, applied, message = r[name]
        # pythonfmu deserializes without the instance (see guard.py): fmi2SetFMUstate refuses.
        assert deserialized == OK and applied == FATAL, (name, r[name])
        assert message.startswith("fmi2SetFMUstate: "), (name, r[name])


def test_a_state_with_invalid_parameters_is_refused(attitude_fmu):
    r = probe(
        """
        u = RawUnit(fmu)
        u.initialize(0.0)
        _, s = u.get_state()
        _, data = u.serialize(s)
        state = json.loads(data)
        state["vars"]["Ix"] = -1.0
        st, p = u.deserialize(json.dumps(state).encode())
        print(json.dumps({"set": u.set_state(p), "message": u.last(ERROR), "Ix": u.get(["Ix"])[0]}))
        """,
        fmu=attitude_fmu,
    )
    assert r["set"] == FATAL and "parameter Ix = -1.0 kg.m2 is out of range" in r["message"]
    assert r["Ix"] > 0


def test_a_charge_that_overflows_the_torque_is_never_a_silent_zero(torque_fmu):
    # Q = 1e300 C: the torque is infinite. No row may show a zero (or NaN) torque for it.
    r = probe(
        """
        u = RawUnit(fmu)
        init = u.initialize(0.0, {"Q": 1e300})
        u.set_real([u.vr["wz"]], [1.0])
        get = u.get_real([u.vr["Mx"]])
        res = {"init": init, "get": get[0], "message": u.last(ERROR), "step": u.do_step(0.0, 1.0),
               "step message": u.last(DISCARD)}
        print(json.dumps(res))
        """,
        fmu=torque_fmu,
    )
    assert r["get"] == FATAL and "no valid value to report for Mx" in r["message"]
    assert "non-finite torque" in r["message"]
    assert r["step"] == DISCARD and "non-finite torque" in r["step message"]


def test_a_field_constant_that_overflows_is_refused_at_initialization(torque_fmu):
    r = probe(
        """
        u = RawUnit(fmu)
        st = u.initialize(0.0, {"B0": 1e308})
        print(json.dumps({"exit": st[-1], "message": u.last(ERROR)}))
        """,
        fmu=torque_fmu,
    )
    assert r["exit"] == FATAL and "non-finite" in r["message"] and "B0" in r["message"]


@pytest.mark.parametrize("unit", UNITS)
def test_many_instances_each_with_refused_calls_do_not_corrupt_the_process(fmu_dir, unit):
    # At filing, one refused call per instance, then free, segfaulted after 34 to 39 instances.
    r = probe(
        f"""
        n = 0
        for k in range(60):
            u = RawUnit(fmu, f"i{{k}}", unzip_dir=None if k == 0 else first)
            first = u.dir
            u.initialize(0.0)
            assert u.get_real([99999])[0] == FATAL
            assert u.set_real([u.vr["{OUTPUT[unit]}"]], [1.0]) == FATAL
            assert u.do_step(0.0, 1.0) == OK
            n += u.call("fmi2Terminate") == OK
            u.free()
        print(json.dumps({{"n": n}}))
        """,
        fmu=fmu_dir / f"{unit}.fmu",
    )
    assert r["n"] == 60


def test_a_torque_that_overflows_the_attitude_is_discarded_not_integrated(attitude_fmu):
    r = probe(
        """
        u = RawUnit(fmu)
        u.initialize(0.0)
        names = ["q1", "q2", "q3", "q4", "wx", "wy", "wz"]
        before = u.get(names)
        u.set_real([u.vr["MX"]], [1e300])
        res = {"step": u.do_step(0.0, 10.0), "message": u.last(DISCARD), "unchanged": u.get(names) == before}
        print(json.dumps(res))
        """,
        fmu=attitude_fmu,
    )
    assert r["step"] == DISCARD and "state is unchanged" in r["message"] and r["unchanged"]
