"""RigidBodyAttitude: Euler's equations (5) and quaternion kinematics (6) as an FMI 2.0
CS slave, integrated inside doStep by DOP853 with error control.

The step size carries over between communication steps and is part of the FMU state, so
a master can roll back (fmi2SetFMUstate) and redo a step bit-identically. Inputs are held
constant over a communication step (or ramped with their rate inputs d<input>dt); the
N-frame torques (two ports, MX..MZ and MX2..MZ2, summed) are rotated into B at every stage.
"""

import math

from pythonfmu.enums import Fmi2Status

from ..physics.attitude import (
    STATE_NAMES,
    angular_momentum_N,
    kinetic_energy,
    project_unit_quaternion,
    rigid_body_rhs,
)
from ..physics.integrate import advance
from ..physics.reference import ATTITUDE
from .guard import GuardedSlave, Mode, finite_number, vars_errors
from .variables import Var, check_range, inp, out, param, register

_I = ("Ix", "Iy", "Iz")
_Q0 = ("q1_0", "q2_0", "q3_0", "q4_0")
_W0 = ("wx_0", "wy_0", "wz_0")
_POS = {"min": 0.0, "open_min": True}

# Registration order fixes the value references (index in this list): keep it, append only.
VARIABLES: list[Var] = [
    param("Ix", "kg.m2", ATTITUDE.Ix, "Principal moment of inertia about body x", **_POS),
    param("Iy", "kg.m2", ATTITUDE.Iy, "Principal moment of inertia about body y", **_POS),
    param("Iz", "kg.m2", ATTITUDE.Iz, "Principal moment of inertia about body z", **_POS),
    param("q1_0", "1", ATTITUDE.q1_0, "Initial attitude quaternion of B relative to N, vector x"),
    param("q2_0", "1", ATTITUDE.q2_0, "Initial attitude quaternion, vector y"),
    param("q3_0", "1", ATTITUDE.q3_0, "Initial attitude quaternion, vector z"),
    param("q4_0", "1", ATTITUDE.q4_0, "Initial attitude quaternion, scalar part (last)"),
    param("wx_0", "rad/s", ATTITUDE.wx_0, "Initial body rate about body x"),
    param("wy_0", "rad/s", ATTITUDE.wy_0, "Initial body rate about body y"),
    param("wz_0", "rad/s", ATTITUDE.wz_0, "Initial body rate about body z"),
    # Below ~100 eps the error estimate is round-off (Hairer I, II.4; scipy uses the same floor).
    param("rtol", "1", ATTITUDE.rtol, "Relative tolerance of the integrator, >= 1e-14", min=1e-14),
    param("atol", "1", ATTITUDE.atol, "Absolute tolerance, on quaternion [1] and rates [rad/s]", **_POS),
    param("max_step", "s", ATTITUDE.max_step, "Largest internal integrator step", **_POS),
    Var(
        "max_steps",
        "parameter",
        "",
        "Most internal steps in one doStep before it is discarded",
        ATTITUDE.max_steps,
        type="Integer",
        min=1,
    ),
    inp("Mx", "N.m", 0.0, "External torque in B, x"),
    inp("My", "N.m", 0.0, "External torque in B, y"),
    inp("Mz", "N.m", 0.0, "External torque in B, z"),
    inp("MX", "N.m", 0.0, "External torque in N, X (rotated into B at every stage)"),
    inp("MY", "N.m", 0.0, "External torque in N, Y"),
    inp("MZ", "N.m", 0.0, "External torque in N, Z"),
    out("q1", "1", "Attitude quaternion of B relative to N, vector x", (), _Q0),
    out("q2", "1", "Attitude quaternion, vector y", (), _Q0),
    out("q3", "1", "Attitude quaternion, vector z", (), _Q0),
    out("q4", "1", "Attitude quaternion, scalar part (last)", (), _Q0),
    out("wx", "rad/s", "Body rate about body x", (), ("wx_0",)),
    out("wy", "rad/s", "Body rate about body y", (), ("wy_0",)),
    out("wz", "rad/s", "Body rate about body z", (), ("wz_0",)),
    out("HX", "N.m.s", "Angular momentum in N, X", (), (*_I, *_Q0, *_W0)),
    out("HY", "N.m.s", "Angular momentum in N, Y", (), (*_I, *_Q0, *_W0)),
    out("HZ", "N.m.s", "Angular momentum in N, Z", (), (*_I, *_Q0, *_W0)),
    out("T_rot", "J", "Rotational kinetic energy", (), (*_I, *_W0)),
    # Appended for higher-order coupling (value references of the above unchanged): the torque
    # inputs vary linearly over a communication step, M(t + s) = M(t) + s dM/dt.
    inp("dMxdt", "N.m/s", 0.0, "Rate of the B-frame torque input x over the step (0: held)"),
    inp("dMydt", "N.m/s", 0.0, "Rate of the B-frame torque input y over the step"),
    inp("dMzdt", "N.m/s", 0.0, "Rate of the B-frame torque input z over the step"),
    inp("dMXdt", "N.m/s", 0.0, "Rate of the N-frame torque input X over the step (0: held)"),
    inp("dMYdt", "N.m/s", 0.0, "Rate of the N-frame torque input Y over the step"),
    inp("dMZdt", "N.m/s", 0.0, "Rate of the N-frame torque input Z over the step"),
    # local, not output: a diagnostic of the integrator, not a result to connect or compare
    Var("n_steps", "local", "", "Accepted internal integrator steps so far", type="Integer"),
    # Appended: a second N-frame torque port, so that two torque sources (e.g. LorentzTorque and
    # EnvironmentTorques) connect without a summing unit; the body sees A(q)(M_N + M_N2).
    inp("MX2", "N.m", 0.0, "Second external torque in N, X (added to MX, rotated into B at every stage)"),
    inp("MY2", "N.m", 0.0, "Second external torque in N, Y"),
    inp("MZ2", "N.m", 0.0, "Second external torque in N, Z"),
    inp("dMX2dt", "N.m/s", 0.0, "Rate of the second N-frame torque input X over the step (0: held)"),
    inp("dMY2dt", "N.m/s", 0.0, "Rate of the second N-frame torque input Y over the step"),
    inp("dMZ2dt", "N.m/s", 0.0, "Rate of the second N-frame torque input Z over the step"),
]
_PARAMS = {v.name: v for v in VARIABLES if v.causality == "parameter"}
_INPUTS = tuple(v.name for v in VARIABLES if v.causality == "input")
_STATE_VARS = (*_PARAMS, *_INPUTS)
_STATE_OUTPUTS = STATE_NAMES

DESCRIPTION = (
    "Rigid-body attitude: Euler's equations and quaternion kinematics (scalar last), "
    "integrated by an embedded Runge-Kutta 8(5,3) method with error control, as an FMI 2.0 CS unit."
)
DEFAULT_EXPERIMENT = {"startTime": 0.0, "stopTime": 100.0, "stepSize": 0.1}


def parameter_errors(values: dict[str, float]) -> list[str]:
    """Messages for invalid parameters, one line each (empty if all are valid)."""
    errors = [m for name, v in _PARAMS.items() if (m := check_range(v, values[name]))]
    Ix, Iy, Iz = (values[n] for n in _I)
    if not errors:
        for a, b, c, na, nb, nc in (
            (Ix, Iy, Iz, "Ix", "Iy", "Iz"),
            (Iy, Iz, Ix, "Iy", "Iz", "Ix"),
            (Iz, Ix, Iy, "Iz", "Ix", "Iy"),
        ):
            if a + b < c:
                errors.append(
                    f"parameters {na} = {a!r}, {nb} = {b!r}, {nc} = {c!r} kg.m2 violate the triangle "
                    f"inequality of a rigid body (valid: {na} + {nb} >= {nc}, and cyclic)"
                )
    qn = math.sqrt(sum(values[n] ** 2 for n in _Q0))
    if not (math.isfinite(qn) and qn > 0.0):
        errors.append(
            f"parameters (q1_0, q2_0, q3_0, q4_0) = {tuple(values[n] for n in _Q0)} have "
            f"norm {qn!r} (valid: finite and non-zero; the quaternion is normalized)"
        )
    return errors


class RigidBodyAttitude(GuardedSlave):
    author = "lorentz-fmu"
    description = DESCRIPTION

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._set_start_values(VARIABLES)
        self._y: list[float] | None = None  # state, set when initialization ends
        self._h = 0.0  # carried step size; 0 lets the integrator choose the first one
        self._steps = 0
        register(self, VARIABLES, self._getter, self._setter)

    # --- FMI seam -----------------------------------------------------------------------
    def _getter(self, name: str):
        if name in _STATE_OUTPUTS:
            i = _STATE_OUTPUTS.index(name)
            return lambda: self._y_now()[i]
        if name in ("HX", "HY", "HZ"):
            i = ("HX", "HY", "HZ").index(name)
            return lambda: self._momentum()[i]
        if name == "T_rot":
            return lambda: kinetic_energy(_vec3(self._y_now()[4:]), self._inertia())
        if name == "n_steps":
            return lambda: self._steps
        return lambda: getattr(self, name)

    def _setter(self, name: str):
        return lambda value: setattr(self, name, value)

    def _exit_initialization(self) -> None:
        errors = parameter_errors({n: getattr(self, n) for n in _PARAMS})
        if errors:
            self.refuse("fmi2ExitInitializationMode", errors)
        q0 = [getattr(self, n) for n in _Q0]
        qn = math.sqrt(sum(x * x for x in q0))
        if abs(qn - 1.0) > 1e-6:
            self.log(f"initial quaternion norm {qn!r} is not 1; it is normalized", Fmi2Status.warning)
        self._y = [x / qn for x in q0] + [getattr(self, n) for n in _W0]
        self._h = 0.0
        self._steps = 0

    def _do_step(self, current_time: float, step_size: float) -> bool:
        M = [getattr(self, n) for n in _INPUTS]
        if not all(math.isfinite(m) for m in M):
            self.log(
                f"doStep at t = {current_time!r} s discarded: torque inputs "
                f"{dict(zip(_INPUTS, M, strict=True))} N.m must be finite; the state is unchanged",
                Fmi2Status.discard,
            )
            return False
        if self._y is None:
            raise RuntimeError("no state: initialization did not end")  # the guard prevents it
        # Both N ports summed once per step (the native unit adds in the same order): with the
        # second port at zero the sum is the first port's value, so one port runs as before.
        M_N = (M[3] + M[12], M[4] + M[13], M[5] + M[14])
        dM_N = (M[9] + M[15], M[10] + M[16], M[11] + M[17])
        rhs = rigid_body_rhs(self._inertia(), _vec3(M[0:3]), M_N, _vec3(M[6:9]), dM_N, current_time)
        res = advance(
            rhs,
            current_time,
            self._y,
            current_time + step_size,
            self._h,
            self.rtol,
            self.atol,
            self.max_step,
            project_unit_quaternion,
            self.max_steps,
        )
        if res.ok and not all(math.isfinite(x) for x in res.y):
            why = "the integration gave a non-finite state (torque too large?)"
            res = res._replace(ok=False, message=why)
        if not res.ok:
            self.log(
                f"doStep at t = {current_time!r} s discarded: {res.message}; the state is unchanged",
                Fmi2Status.discard,
            )
            return False
        self._t, self._y, self._h = res.t, res.y, res.h
        self._steps += res.steps
        return True

    def _state(self) -> dict:
        return {
            "t": self._t,
            "y": None if self._y is None else list(self._y),  # a copy: the state must not change
            "h": self._h,
            "steps": self._steps,
            "vars": {n: getattr(self, n) for n in _STATE_VARS},
        }

    def _state_errors(self, state: dict) -> list[str]:
        errors = vars_errors(state["vars"], VARIABLES, _STATE_VARS)
        y, mode = state["y"], state["mode"]
        if mode >= Mode.STEP_COMPLETE:
            if not (isinstance(y, list) and len(y) == len(STATE_NAMES) and all(map(finite_number, y))):
                n = len(STATE_NAMES)
                errors.append(f"y = {y!r} is not {n} finite numbers ({', '.join(STATE_NAMES)})")
        elif y is not None:
            errors.append(f"y = {y!r} before initialization ends (must be null)")
        if not finite_number(state["t"]):
            errors.append(f"t = {state['t']!r} s is not a finite time")
        if not (finite_number(state["h"]) and state["h"] >= 0.0):
            errors.append(f"h = {state['h']!r} s is not a finite step size >= 0")
        if not (finite_number(state["steps"], integer=True) and state["steps"] >= 0):
            errors.append(f"steps = {state['steps']!r} is not a count")
        if not errors and mode >= Mode.STEP_COMPLETE:
            errors += parameter_errors({n: state["vars"][n] for n in _PARAMS})
        return errors

    def _apply_state(self, state: dict) -> None:
        for n, value in state["vars"].items():
            setattr(self, n, value)
        self._t, self._h, self._steps = float(state["t"]), float(state["h"]), state["steps"]
        self._y = None if state["y"] is None else [float(x) for x in state["y"]]

    # --- helpers ------------------------------------------------------------------------
    def _inertia(self) -> tuple[float, float, float]:
        return (self.Ix, self.Iy, self.Iz)

    def _y_now(self) -> list[float]:
        if self._y is not None:
            return self._y
        # Before initialization ends: the (normalized) start values, for InitialUnknowns.
        q0 = [getattr(self, n) for n in _Q0]
        qn = math.sqrt(sum(x * x for x in q0))
        q = [x / qn for x in q0] if math.isfinite(qn) and qn > 0.0 else [0.0, 0.0, 0.0, 1.0]
        return q + [getattr(self, n) for n in _W0]

    def _momentum(self) -> tuple[float, float, float]:
        y = self._y_now()
        return angular_momentum_N((y[0], y[1], y[2], y[3]), _vec3(y[4:]), self._inertia())


def _vec3(v) -> tuple[float, float, float]:
    return (v[0], v[1], v[2])
