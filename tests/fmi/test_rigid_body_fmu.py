"""RigidBodyAttitude.fmu through fmpy: closed forms, Jacobi elliptic solution, conservation
laws, an independent scipy integration, FMU state rollback and bad input."""

import math

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu
from lorentz_fmu.cosim.instance import DISCARD, FATAL, OK, FmuInstance
from lorentz_fmu.physics import reference as ref
from scipy.integrate import solve_ivp
from scipy.special import ellipj, ellipkinc

STATE = ["q1", "q2", "q3", "q4", "wx", "wy", "wz"]
TORQUE_B = ["Mx", "My", "Mz"]
TORQUE_N = ["MX", "MY", "MZ"]


def run(fmu, stop, step, params=None, inputs=None, outputs=STATE, name="attitude"):
    """Outputs at every communication point, as an array (time first)."""
    with FmuInstance(fmu, name) as u:
        u.initialize(0.0, values=params or {})
        if inputs:
            u.set(inputs)
        n = round(stop / step)
        rows = [[0.0, *u.get(outputs)]]
        for k in range(n):
            assert u.do_step(k * step, step) == OK, u.problems()
            rows.append([(k + 1) * step, *u.get(outputs)])
        return np.array(rows)


def jacobi_rates(inertia, w0, t):
    """rad/s: torque-free body rates of an asymmetric body spinning near its major axis
    (Landau & Lifshitz, Mechanics, 3rd ed., §37), for I1 < I2 < I3 and M² > 2 E I2."""
    I1, I2, I3 = inertia
    w0 = np.asarray(w0, float)
    two_E = float(np.sum(np.array(inertia) * w0**2))
    M2 = float(np.sum((np.array(inertia) * w0) ** 2))
    assert I1 < I2 < I3 and M2 > two_E * I2
    A1 = math.sqrt((two_E * I3 - M2) / (I1 * (I3 - I1)))
    A2 = math.sqrt((two_E * I3 - M2) / (I2 * (I3 - I2)))
    A3 = math.sqrt((M2 - two_E * I1) / (I3 * (I3 - I1)))
    lam = math.sqrt((I3 - I2) * (M2 - two_E * I1) / (I1 * I2 * I3))
    m = (I2 - I1) * (two_E * I3 - M2) / ((I3 - I2) * (M2 - two_E * I1))
    tau0 = ellipkinc(math.atan2(w0[1] / A2, w0[0] / A1), m)
    sn, cn, dn, _ = ellipj(lam * np.asarray(t) + tau0, m)
    return np.array([A1 * cn, A2 * sn, math.copysign(A3, w0[2]) * dn]), np.array([A1, A2, A3])


def test_fmpy_validate_finds_no_problems(attitude_fmu):
    assert validate_fmu(str(attitude_fmu)) == []


AXISYMMETRIC_REL_TOL = 1e-9


def test_axisymmetric_transverse_rate_against_closed_form(attitude_fmu):
    Ix, Iz, wz, w0 = 8.5, 12.4, 3.56, 0.05
    stop = 10 * 2 * math.pi / wz  # ten spin periods
    res = run(
        attitude_fmu, stop, stop / 200, {"Ix": Ix, "Iy": Ix, "Iz": Iz, "wx_0": w0, "wy_0": 0.0, "wz_0": wz}
    )
    t = res[:, 0]
    lam = (Iz - Ix) * wz / Ix  # rad/s, the transverse rate turns at this rate in B
    err = np.hypot(res[:, 5] - w0 * np.cos(lam * t), res[:, 6] - w0 * np.sin(lam * t)).max() / w0
    assert err < AXISYMMETRIC_REL_TOL
    assert np.abs(res[:, 7] - wz).max() < AXISYMMETRIC_REL_TOL * wz


JACOBI_REL_TOL = 1e-8


def test_asymmetric_rates_against_jacobi_elliptic_solution(attitude_fmu):
    res = run(attitude_fmu, 1000.0, 1.0)
    expected, amplitude = jacobi_rates(ref.INERTIA, ref.W0, res[:, 0])
    err = (np.abs(res[:, 5:8] - expected.T) / amplitude).max()
    assert err < JACOBI_REL_TOL


CONSERVATION_REL_TOL = 1e-10
UNIT_NORM_TOL = 1e-12


def test_momentum_energy_and_unit_norm_conserved_over_1e4_s(attitude_fmu):
    res = run(attitude_fmu, 1e4, 10.0, outputs=[*STATE, "HX", "HY", "HZ", "T_rot"])
    H = res[:, 8:11]
    T = res[:, 11]
    assert np.abs(H - H[0]).max() / np.linalg.norm(H[0]) < CONSERVATION_REL_TOL
    assert np.abs(T - T[0]).max() / T[0] < CONSERVATION_REL_TOL
    assert np.abs(np.linalg.norm(res[:, 1:5], axis=1) - 1.0).max() < UNIT_NORM_TOL
    # and H is I ω seen from N: check the output against the state
    i = -1
    q1, q2, q3, q4 = res[i, 1:5]
    A = np.array(
        [
            [q1**2 - q2**2 - q3**2 + q4**2, 2 * (q1 * q2 + q3 * q4), 2 * (q1 * q3 - q2 * q4)],
            [2 * (q1 * q2 - q3 * q4), -(q1**2) + q2**2 - q3**2 + q4**2, 2 * (q2 * q3 + q1 * q4)],
            [2 * (q1 * q3 + q2 * q4), 2 * (q2 * q3 - q1 * q4), -(q1**2) - q2**2 + q3**2 + q4**2],
        ]
    )
    assert np.allclose(A.T @ (np.array(ref.INERTIA) * res[i, 5:8]), H[i], rtol=1e-13, atol=0)


def test_constant_torque_from_rest_about_a_principal_axis(attitude_fmu):
    Mz, Iz = 0.01, ref.INERTIA[2]
    rest = {"wx_0": 0.0, "wy_0": 0.0, "wz_0": 0.0}
    res = run(attitude_fmu, 100.0, 0.5, rest, {"Mz": Mz})
    t = res[1:, 0]
    assert np.abs(res[1:, 7] - Mz * t / Iz).max() <= 1e-12 * Mz * t[-1] / Iz
    theta = Mz * t**2 / (2 * Iz)
    q_expected = np.column_stack([0 * t, 0 * t, np.sin(theta / 2), np.cos(theta / 2)])
    assert np.abs(res[1:, 1:5] - q_expected).max() < 1e-9


def test_N_frame_torque_equals_B_frame_torque_when_the_body_turns_about_it(attitude_fmu):
    # From rest, a torque along body z turns the body about z, which stays fixed in N:
    # the same torque given in N (Aᵀ(q0) e_z Mz) must give the same motion.
    q0 = np.array([0.3, -0.5, 0.2, 0.7])
    q0 /= np.linalg.norm(q0)
    q1, q2, q3, q4 = q0
    z_in_N = np.array([2 * (q1 * q3 + q2 * q4), 2 * (q2 * q3 - q1 * q4), -(q1**2) - q2**2 + q3**2 + q4**2])
    params = {"q1_0": q1, "q2_0": q2, "q3_0": q3, "q4_0": q4, "wx_0": 0.0, "wy_0": 0.0, "wz_0": 0.0}
    Mz = 0.02
    body = run(attitude_fmu, 50.0, 1.0, params, {"Mz": Mz})
    inertial = run(attitude_fmu, 50.0, 1.0, params, dict(zip(TORQUE_N, Mz * z_in_N, strict=True)))
    assert np.abs(body - inertial).max() < 1e-12


def scipy_attitude(inertia, q0, w0, M_N, stop, t_eval):
    """The same equations (5), (6) by scipy's DOP853, torque given in N and rotated with
    numpy at every evaluation: shares no code with the FMU."""
    inertia = np.array(inertia)

    def f(t, y):
        q, w = y[:4], y[4:]
        qv, q4 = q[:3], q[3]
        A = (
            (q4**2 - qv @ qv) * np.eye(3)
            + 2 * np.outer(qv, qv)
            - 2 * q4 * np.array([[0, -qv[2], qv[1]], [qv[2], 0, -qv[0]], [-qv[1], qv[0], 0]])
        )
        M = A @ M_N
        Omega = np.array(
            [[0, w[2], -w[1], w[0]], [-w[2], 0, w[0], w[1]], [w[1], -w[0], 0, w[2]], [-w[0], -w[1], -w[2], 0]]
        )
        return np.concatenate([0.5 * Omega @ q, (M - np.cross(w, inertia * w)) / inertia])

    sol = solve_ivp(
        f, (0, stop), np.concatenate([q0, w0]), method="DOP853", rtol=1e-12, atol=1e-12, t_eval=t_eval
    )
    return sol.y.T


INDEPENDENT_STATE_TOL = 1e-9  # two integrators at ~1e-12 local tolerance, over 100 s


def test_N_frame_torque_on_a_spinning_body_against_scipy(attitude_fmu):
    M_N = np.array([2e-3, -1e-3, 5e-4])
    res = run(attitude_fmu, 100.0, 0.5, None, dict(zip(TORQUE_N, M_N, strict=True)))
    ref_states = scipy_attitude(ref.INERTIA, ref.Q0, ref.W0, M_N, 100.0, res[:, 0])
    assert np.abs(res[:, 1:] - ref_states).max() < INDEPENDENT_STATE_TOL
    # The rotation matters: holding the initial B-frame torque gives a different motion.
    held = run(attitude_fmu, 100.0, 0.5, None, dict(zip(TORQUE_B, M_N, strict=True)))
    assert np.abs(held[:, 5:] - ref_states[:, 4:]).max() > 1e3 * INDEPENDENT_STATE_TOL


STEP_INDEPENDENCE_TOL = 1e-10


def test_result_does_not_depend_on_the_communication_step(attitude_fmu):
    coarse = run(attitude_fmu, 100.0, 1.0)
    fine = run(attitude_fmu, 100.0, 0.01)
    assert np.abs(coarse[:, 1:] - fine[::100, 1:]).max() < STEP_INDEPENDENCE_TOL


def test_communication_steps_from_1e_minus_4_to_1e3_s(attitude_fmu):
    with FmuInstance(attitude_fmu, "attitude") as u:
        u.initialize(0.0)
        t = 0.0
        for h in [1e-4] * 5 + [1e3]:
            assert u.do_step(t, h) == OK
            t += h
        expected, amplitude = jacobi_rates(ref.INERTIA, ref.W0, t)
        assert (np.abs(np.array(u.get(["wx", "wy", "wz"])) - expected) / amplitude).max() < JACOBI_REL_TOL


def test_fmu_state_rollback_redoes_steps_bit_identically(attitude_fmu):
    outputs = [*STATE, "HX", "T_rot", "n_steps"]
    with FmuInstance(attitude_fmu, "attitude") as u:
        u.initialize(0.0)
        u.set({"MX": 1e-3, "Mz": -2e-3})
        for k in range(3):
            assert u.do_step(0.3 * k, 0.3) == OK
        state = u.slave.getFMUstate()
        serialized = u.slave.serializeFMUstate(state)

        def ten_steps():
            rows = []
            for k in range(3, 13):
                assert u.do_step(0.3 * k, 0.3) == OK
                rows.append(u.get(outputs))
            return rows

        first = ten_steps()
        u.slave.setFMUstate(state)
        assert ten_steps() == first
        u.slave.setFMUstate(u.slave.deSerializeFMUstate(serialized))
        assert ten_steps() == first
        u.slave.freeFMUstate(state)


BAD_PARAMETERS = [
    ({"Ix": 0.0}, "Ix = 0.0 kg.m2", "0 < Ix"),
    ({"Iy": -1.0}, "Iy = -1.0 kg.m2", "0 < Iy"),
    ({"Ix": 1.0, "Iy": 1.0, "Iz": 3.0}, "triangle inequality", "Ix + Iy >= Iz"),
    ({"Ix": 5.0, "Iy": 1.0, "Iz": 1.5}, "triangle inequality", "Iy + Iz >= Ix"),
    ({"q1_0": 0.0, "q2_0": 0.0, "q3_0": 0.0, "q4_0": 0.0}, "norm 0.0", "non-zero"),
    ({"q4_0": math.nan}, "q4_0 = nan", "finite"),
    ({"rtol": 0.0}, "rtol = 0.0", "1e-14 <= rtol"),
    ({"rtol": 1e-30}, "rtol = 1e-30", "1e-14 <= rtol"),
    ({"max_steps": 0}, "max_steps = 0", "1 <= max_steps"),
    ({"atol": -1e-9}, "atol = -1e-09", "0 < atol"),
    ({"max_step": 0.0}, "max_step = 0.0 s", "0 < max_step"),
]


@pytest.mark.parametrize(("values", "text", "valid"), BAD_PARAMETERS)
def test_bad_parameters_are_rejected_with_a_clear_message(attitude_fmu, values, text, valid):
    with FmuInstance(attitude_fmu, "attitude") as u:
        with pytest.raises(FMICallException) as exc:
            u.initialize(0.0, values=values)
        assert exc.value.status == FATAL
        errors = [m.message for m in u.messages if m.status == 3]
        assert any(text in e and valid in e for e in errors), errors


@pytest.mark.parametrize("bad", [math.nan, math.inf])
def test_non_finite_torque_discards_the_step_and_keeps_the_state(attitude_fmu, bad):
    with FmuInstance(attitude_fmu, "attitude") as u:
        u.initialize(0.0)
        assert u.do_step(0.0, 0.1) == OK
        before = u.get(STATE)
        u.set({"MY": bad})
        assert u.do_step(0.1, 0.1) == DISCARD
        assert u.get(STATE) == before
        (msg,) = [m.message for m in u.messages if m.status == DISCARD]
        assert "MY" in msg and "finite" in msg and "t = 0.1 s" in msg
        u.set({"MY": 0.0})
        assert u.do_step(0.1, 0.1) == OK  # the master may retry with good inputs


def test_unreachable_tolerance_discards_with_a_message_not_a_hang(attitude_fmu):
    # atol = 1e-300 asks the zero quaternion components for 300 digits: step-size underflow.
    with FmuInstance(attitude_fmu, "attitude") as u:
        u.initialize(0.0, values={"rtol": 1e-14, "atol": 1e-300})
        before = u.get(STATE)
        assert u.do_step(0.0, 100.0) == DISCARD
        assert u.get(STATE) == before
        (msg,) = [m.message for m in u.messages if m.status == DISCARD]
        assert "step size underflow" in msg and "cannot meet rtol = 1e-14, atol = 1e-300" in msg


def test_work_limit_discards_a_step_that_needs_too_many_internal_steps(attitude_fmu):
    with FmuInstance(attitude_fmu, "attitude") as u:
        u.initialize(0.0, values={"max_steps": 100})
        assert u.do_step(0.0, 1.0) == OK  # about ten internal steps
        before = u.get(STATE)
        assert u.do_step(1.0, 1000.0) == DISCARD  # about ten thousand
        assert u.get(STATE) == before
        (msg,) = [m.message for m in u.messages if m.status == DISCARD]
        assert "100 internal steps without reaching t = 1001.0 s" in msg


def test_a_torque_ramp_gives_the_closed_form_of_a_body_at_rest(attitude_fmu):
    # Mz(t) = k t from rest about a principal axis: wz = k t² / (2 Iz), angle = k t³ / (6 Iz).
    k, Iz = 1e-3, ref.INERTIA[2]
    rest = {"wx_0": 0.0, "wy_0": 0.0, "wz_0": 0.0}
    with FmuInstance(attitude_fmu, "attitude") as u:
        u.initialize(0.0, values=rest)
        t = 0.0
        for _ in range(20):  # the master gives each step's start value and rate
            u.set({"Mz": k * t, "dMzdt": k})
            assert u.do_step(t, 2.5) == OK
            t += 2.5
        wz, q3, q4 = u.get(["wz", "q3", "q4"])
    assert wz == pytest.approx(k * t**2 / (2 * Iz), rel=1e-12)
    angle = k * t**3 / (6 * Iz)
    assert q3 == pytest.approx(math.sin(angle / 2), abs=1e-9) and q4 == pytest.approx(
        math.cos(angle / 2), abs=1e-9
    )
