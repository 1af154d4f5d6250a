"""Charge control (issue 14) through the FMUs of both builds: the ChargeController unit (its
law against an independent numpy statement of MODEL.md's, the exact charging, the refusals,
the state roll-back) and LorentzTorque's charge input and torque per coulomb."""

import math

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException
from lorentz_fmu.cosim.instance import DISCARD, OK, FmuInstance

OUTPUTS = ["Q", "angle", "Q_cmd", "fall_rate", "fall_rate_max"]
TORQUE_OUT = ["Mx", "My", "Mz", "MX", "MY", "MZ", "MqX", "MqY", "MqZ", "Mqx", "Mqy", "Mqz"]
ATTITUDE_IN = {"q1": 0.1, "q2": -0.2, "q3": 0.3, "q4": 0.9, "wx": 0.01, "wy": 0.02, "wz": 3.56}
ANGLE_TOL = 1e-14  # rad, atan2 of the same vectors by numpy
RATE_REL_TOL = 1e-12  # 1, of the fall rates (a few roundings of the same quotient)
LINEAR_REL_TOL = 1e-14  # 1, of the torque: M(Q) against Q M(1 C)


@pytest.fixture(scope="module", params=["python", "native"])
def build(request, fmu_dir):
    """(controller FMU, torque FMU) of one build."""
    folder = fmu_dir if request.param == "python" else request.getfixturevalue("native_dir")
    return folder / "ChargeController.fmu", folder / "LorentzTorque.fmu"


def numpy_law(H, Mq, target, q_max, width):
    """MODEL.md's law, written again with numpy: (Q_cmd, angle, fall_rate_max)."""
    H, Mq, t = np.asarray(H, float), np.asarray(Mq, float), np.asarray(target, float)
    t = t / np.linalg.norm(t)
    H_hat = H / np.linalg.norm(H)
    angle = math.atan2(np.linalg.norm(np.cross(H_hat, t)), H_hat @ t)
    e1 = t - (t @ H_hat) * H_hat  # e'
    s = (e1 @ Mq) / np.linalg.norm(Mq)
    q_cmd = q_max * (np.clip(s / width, -1, 1) if width > 0 else np.sign(s))
    bound = q_max * abs(e1 @ Mq) / (np.linalg.norm(e1) * np.linalg.norm(H))
    return float(q_cmd), angle, float(bound)


def random_case(rng):
    return {
        "params": {
            "target_X": float(rng.normal()),
            "target_Y": float(rng.normal()),
            "target_Z": float(rng.normal()),
            "Q_max": float(10 ** rng.uniform(-3, 1)),
            "width": float(rng.choice([0.0, 10 ** rng.uniform(-3, 0)])),
            "tau": float(rng.choice([0.0, 10 ** rng.uniform(-1, 3)])),
        },
        "inputs": [
            {
                **dict(zip(("HX", "HY", "HZ"), map(float, rng.normal(scale=40.0, size=3)), strict=True)),
                **dict(zip(("MqX", "MqY", "MqZ"), map(float, rng.normal(scale=1e-5, size=3)), strict=True)),
            }
            for _ in range(6)
        ],
    }


def run_controller(fmu, params, inputs, h):
    rows = []
    with FmuInstance(fmu, "controller") as u:
        u.initialize(0.0, values=params)
        for k, values in enumerate(inputs):
            u.set(values)
            rows.append(u.get(OUTPUTS))
            assert u.do_step(k * h, h) == OK
            rows.append(u.get(OUTPUTS))
    return np.array(rows)


def test_law_and_charging_against_numpy_and_the_closed_form(build):
    controller, _ = build
    rng = np.random.default_rng(1414)
    for _ in range(4):
        case = random_case(rng)
        p, h = case["params"], 7.0
        rows = run_controller(controller, p, case["inputs"], h)
        q = 0.0  # C, Q0's default
        for k, values in enumerate(case["inputs"]):
            H = [values[n] for n in ("HX", "HY", "HZ")]
            Mq = [values[n] for n in ("MqX", "MqY", "MqZ")]
            target = [p["target_X"], p["target_Y"], p["target_Z"]]
            q_cmd, angle, bound = numpy_law(H, Mq, target, p["Q_max"], p["width"])
            before, after = rows[2 * k], rows[2 * k + 1]
            assert before[2] == pytest.approx(q_cmd, rel=1e-12, abs=1e-15 * p["Q_max"])
            assert abs(before[1] - angle) <= ANGLE_TOL
            assert before[4] == pytest.approx(bound, rel=RATE_REL_TOL)
            # dθ/dt = -Q (e.Mq)/|H|: the fall rate of the charge, never faster than the bound
            assert abs(before[3]) <= before[4] * (1 + RATE_REL_TOL)
            q_now = q_cmd if p["tau"] == 0 else q
            assert before[0] == pytest.approx(q_now, rel=1e-12, abs=1e-300)
            # exact first-order charging over the step, the command held
            q = q_cmd if p["tau"] == 0 else q_cmd + (q_now - q_cmd) * math.exp(-h / p["tau"])
            assert after[0] == pytest.approx(q, rel=1e-12, abs=1e-15 * p["Q_max"])
            assert abs(after[0]) <= p["Q_max"]


def test_the_charge_never_leaves_q_max_for_wild_inputs(build):
    controller, _ = build
    rng = np.random.default_rng(7)
    params = {"Q_max": 0.3, "tau": 5.0, "Q0": -0.3, "width": 0.0}
    inputs = [
        {
            n: float(rng.choice([-1, 1]) * 10 ** rng.uniform(-300, 300))
            for n in ("HX", "HY", "HZ", "MqX", "MqY", "MqZ")
        }
        for _ in range(40)
    ]
    with FmuInstance(controller, "controller") as u:
        u.initialize(0.0, values=params)
        for k, values in enumerate(inputs):
            u.set(values)
            status = u.do_step(float(k), 1.0)
            assert status in (OK, DISCARD)
            if status == DISCARD:  # an overflow of the law: logged, the state kept, retried
                u.set({"HX": 0.0, "HY": 0.0, "HZ": 1.0, "MqX": 1.0, "MqY": 0.0, "MqZ": 0.0})
                assert u.do_step(float(k), 1.0) == OK
            assert abs(u.get(["Q"])[0]) <= 0.3


def test_both_builds_agree_bit_for_bit(fmu_dir, build):
    controller, _ = build
    rng = np.random.default_rng(99)
    for _ in range(3):
        case = random_case(rng)
        mine = run_controller(controller, case["params"], case["inputs"], 3.0)
        reference = run_controller(fmu_dir / "ChargeController.fmu", case["params"], case["inputs"], 3.0)
        assert np.array_equal(mine, reference)


BAD_PARAMETERS = [
    ({"target_X": 0.0, "target_Y": 0.0, "target_Z": 0.0}, "(target_X, target_Y, target_Z) = (0.0, 0.0, 0.0)"),
    ({"target_Y": math.inf}, "target_Y = inf"),
    ({"Q_max": 0.0}, "Q_max = 0.0 C is out of range (valid: 0 < Q_max C)"),
    ({"tau": -1.0}, "tau = -1.0 s is out of range (valid: 0 <= tau s)"),
    ({"width": -0.1}, "width = -0.1 is out of range (valid: 0 <= width)"),
    ({"Q0": 2.0}, "Q0 = 2.0 C is out of range (valid: -Q_max <= Q0 <= Q_max, Q_max = 1.0 C)"),
]


@pytest.mark.parametrize(("values", "text"), BAD_PARAMETERS)
def test_bad_parameters_are_refused_naming_them(build, values, text):
    controller, _ = build
    with FmuInstance(controller, "controller") as u:
        with pytest.raises(FMICallException):
            u.initialize(0.0, values=values)
        errors = [m.message for m in u.messages if m.status >= 3]
        assert any(text in e for e in errors), errors


def test_zero_angular_momentum_discards_the_step_and_keeps_the_charge(build):
    controller, _ = build
    with FmuInstance(controller, "controller") as u:
        u.initialize(0.0, values={"tau": 10.0, "Q0": 0.5})
        u.set({"MqX": 1e-5})
        assert u.do_step(0.0, 1.0) == OK
        q = u.get(["Q"])[0]
        u.set({"HX": 0.0, "HY": 0.0, "HZ": 0.0})
        assert u.do_step(1.0, 1.0) == DISCARD
        assert any("(HX, HY, HZ) = (0.0, 0.0, 0.0)" in m.message for m in u.messages if m.status == DISCARD)
        u.set({"HZ": 44.0})
        assert u.get(["Q"])[0] == q
        assert u.do_step(1.0, 1.0) == OK


def test_a_rolled_back_step_is_redone_bit_identically(build):
    controller, _ = build
    with FmuInstance(controller, "controller") as u:
        u.initialize(0.0, values={"tau": 30.0, "target_X": 0.2})
        u.set({"HZ": 44.0, "MqX": 1e-5, "MqY": 2e-6})
        for k in range(3):
            assert u.do_step(float(k), 1.0) == OK
        state = u.get_state()
        assert u.do_step(3.0, 1.0) == OK
        first = u.get(OUTPUTS)
        u.set_state(state)
        assert u.get(OUTPUTS) != first  # back at t = 3 s: the charge of then
        assert u.do_step(3.0, 1.0) == OK
        assert u.get(OUTPUTS) == first
        # and through the serialized bytes
        u.set_state(u.slave.deSerializeFMUstate(u.slave.serializeFMUstate(state)))
        assert u.do_step(3.0, 1.0) == OK
        assert u.get(OUTPUTS) == first
        u.free_state(state)


# --- LorentzTorque's charge input ----------------------------------------------------------


def torque_outputs(fmu, params, inputs):
    with FmuInstance(fmu, "torque") as u:
        u.initialize(0.0, values=params)
        u.set(inputs)
        before = u.get(TORQUE_OUT)
        assert u.do_step(0.0, 60.0) == OK
        return before, u.get(TORQUE_OUT)


@pytest.mark.parametrize("model", [1, 2])
def test_the_input_charge_gives_the_parameter_charges_torque(build, model):
    _, torque = build
    base = {"torque_model": model, "cx": 0.1 if model == 2 else 0.0}
    by_param = torque_outputs(torque, {**base, "Q": 0.37}, {**ATTITUDE_IN, "Q_in": -5.0})
    by_input = torque_outputs(
        torque, {**base, "Q": -5.0, "charge_from_input": True}, {**ATTITUDE_IN, "Q_in": 0.37}
    )
    assert by_input == by_param  # the same operations on the same charge


@pytest.mark.parametrize("model", [1, 2])
def test_the_torque_is_linear_in_the_charge(build, model):
    _, torque = build
    base = {"torque_model": model, "cx": 0.1 if model == 2 else 0.0, "charge_from_input": True}
    for charge in (1.0, -0.25, 3e-7):
        for row in torque_outputs(torque, base, {**ATTITUDE_IN, "Q_in": charge}):
            M = np.array(row[:6])  # Mx..Mz (B), MX..MZ (N)
            Mq = np.array([*row[9:12], *row[6:9]])  # Mqx..Mqz (B), MqX..MqZ (N): as M's
            # Q rounds once more in M's products than in Q Mq: a few ulps of the largest component
            assert np.max(np.abs(M - charge * Mq)) <= LINEAR_REL_TOL * np.max(np.abs(M))


def test_a_non_finite_input_charge_discards_only_when_it_is_used(build):
    _, torque = build
    for from_input, status in ((True, DISCARD), (False, OK)):
        with FmuInstance(torque, "torque") as u:
            u.initialize(0.0, values={"charge_from_input": from_input})
            u.set({**ATTITUDE_IN, "Q_in": math.nan})
            assert u.do_step(0.0, 1.0) == status
            if status == DISCARD:
                assert any("Q_in = nan C" in m.message for m in u.messages if m.status == DISCARD)
