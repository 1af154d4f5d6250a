"""ChargeController: the charge-modulation attitude law of physics/charge_control.py as an
FMI 2.0 CS slave.

Thin by design: it declares the variables, calls the physics and keeps the charge. Inputs
are the attitude unit's angular momentum in N (HX..HZ: V depends on H alone, and taking H
instead of q, w spares this unit the inertia, which would be a second copy of the attitude
unit's parameters) and the torque unit's torque per coulomb in N (MqX..MqZ). The charge Q is
the unit's state (tau > 0), advanced exactly over a step with the command held; with tau = 0
it is the command itself, a direct feedthrough of the inputs. Other outputs are evaluated
lazily from the current inputs.
"""

import math

from pythonfmu.enums import Fmi2Status

from ..physics.charge_control import charge_after, control, fall_rate, unit_target
from ..physics.vec import norm
from .guard import GuardedSlave, Mode, finite_number, vars_errors
from .variables import check_range, inp, out, param, register

_TARGET = ("target_X", "target_Y", "target_Z")
_H = ("HX", "HY", "HZ")
_MQ = ("MqX", "MqY", "MqZ")
_LAW = (*_TARGET, "Q_max", "width")
_POS = {"min": 0.0, "open_min": True}

# Registration order fixes the value references (index in this list): keep it, append only.
VARIABLES = [
    param("target_X", "1", 0.0, "Target direction of the angular momentum in N, X (normalized)"),
    param("target_Y", "1", 0.0, "Target direction in N, Y"),
    param("target_Z", "1", 1.0, "Target direction in N, Z"),
    param("Q_max", "C", 1.0, "Largest charge magnitude the charging system can hold", **_POS),
    param("tau", "s", 0.0, "Time constant of the first-order charging system (0: instantaneous)", min=0.0),
    param(
        "width",
        "1",
        0.01,
        "Smooth-saturation width on s = e'.Mq/|Mq| (0: bang-bang): Q_cmd = Q_max sat(s/width)",
        min=0.0,
    ),
    param("Q0", "C", 0.0, "Charge at the start, |Q0| <= Q_max (used if tau > 0)"),
    # H starts along Z so that the unit answers before its inputs are connected
    inp("HX", "N.m.s", 0.0, "Angular momentum in N, X (the attitude unit's HX)"),
    inp("HY", "N.m.s", 0.0, "Angular momentum in N, Y"),
    inp("HZ", "N.m.s", 1.0, "Angular momentum in N, Z"),
    inp("MqX", "N.m/C", 0.0, "Torque per coulomb in N, X (the torque unit's MqX)"),
    inp("MqY", "N.m/C", 0.0, "Torque per coulomb in N, Y"),
    inp("MqZ", "N.m/C", 0.0, "Torque per coulomb in N, Z"),
    out("Q", "C", "Charge of the satellite, within +-Q_max", (*_H, *_MQ), (*_LAW, "tau", "Q0", *_H, *_MQ)),
    out("angle", "rad", "Angle between H and the target", _H, (*_TARGET, *_H)),
    out("Q_cmd", "C", "Charge the law commands now", (*_H, *_MQ), (*_LAW, *_H, *_MQ)),
    out(
        "fall_rate",
        "rad/s",
        "Rate at which the angle falls under the charge Q, Q (e.Mq)/|H|",
        (*_H, *_MQ),
        (*_LAW, "tau", "Q0", *_H, *_MQ),
    ),
    out(
        "fall_rate_max",
        "rad/s",
        "Fastest any |Q| <= Q_max could make the angle fall now, Q_max |e.Mq|/|H|",
        (*_H, *_MQ),
        (*_TARGET, "Q_max", *_H, *_MQ),
    ),
]
_PARAMS = {v.name: v for v in VARIABLES if v.causality == "parameter"}
_INPUTS = tuple(v.name for v in VARIABLES if v.causality == "input")
_OUTPUTS = tuple(v.name for v in VARIABLES if v.causality == "output")
_STATE_VARS = (*_PARAMS, *_INPUTS)

DESCRIPTION = (
    "Charge-modulation attitude control: a saturated Lyapunov law that turns the angular momentum "
    "toward a target by the satellite's charge (first-order charging dynamics), as an FMI 2.0 CS unit."
)
DEFAULT_EXPERIMENT = {"startTime": 0.0, "stopTime": 5989.0, "stepSize": 1.0}


def parameter_errors(values: dict[str, float]) -> list[str]:
    """Messages for invalid parameters, one line each (empty if all are valid)."""
    errors = [m for name, v in _PARAMS.items() if (m := check_range(v, values[name]))]
    try:
        unit_target((values["target_X"], values["target_Y"], values["target_Z"]))
    except ValueError as exc:
        errors.append(str(exc))
    q0, q_max = values["Q0"], values["Q_max"]
    if not errors and abs(q0) > q_max:
        errors.append(
            f"parameter Q0 = {q0!r} C is out of range (valid: -Q_max <= Q0 <= Q_max, Q_max = {q_max!r} C)"
        )
    return errors


class ChargeController(GuardedSlave):
    author = "lorentz-fmu"
    description = DESCRIPTION

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._set_start_values(VARIABLES)
        self._charge: float | None = None  # C, the state once initialization ends (tau > 0)
        self._values = dict.fromkeys(_OUTPUTS, math.nan)
        self._dirty = True
        self._input_error = ""
        register(self, VARIABLES, self._lazy_getter, self._setter)

    # --- FMI seam -----------------------------------------------------------------------
    def _setter(self, name: str):
        def set_(value) -> None:
            setattr(self, name, value)
            self._dirty = True

        return set_

    def _exit_initialization(self) -> None:
        errors = parameter_errors({n: getattr(self, n) for n in _PARAMS})
        if errors:
            self.refuse("fmi2ExitInitializationMode", errors)
        self._charge = float(self.Q0)
        self._dirty = True

    def _do_step(self, current_time: float, step_size: float) -> bool:
        if self._dirty:
            self._evaluate()
        if self._input_error:
            self.log(f"doStep at t = {current_time!r} s discarded: {self._input_error}", Fmi2Status.discard)
            return False
        # the command of the inputs at the step's start, held over the step
        self._charge = charge_after(self._q(), self._values["Q_cmd"], self.tau, step_size)
        self._t = current_time + step_size
        self._dirty = True
        return True

    def _no_value_reason(self) -> str:
        errors = parameter_errors({n: getattr(self, n) for n in _PARAMS})
        return "; ".join(errors) if errors else self._input_error

    def _state(self) -> dict:
        return {"t": self._t, "charge": self._charge, "vars": {n: getattr(self, n) for n in _STATE_VARS}}

    def _state_errors(self, state: dict) -> list[str]:
        errors = vars_errors(state["vars"], VARIABLES, _STATE_VARS)
        if not finite_number(state["t"]):
            errors.append(f"t = {state['t']!r} s is not a finite time")
        charge, mode = state["charge"], state["mode"]
        if mode >= Mode.STEP_COMPLETE:
            if not finite_number(charge):
                errors.append(f"charge = {charge!r} C is not a finite number")
            if not errors:
                errors += parameter_errors({n: state["vars"][n] for n in _PARAMS})
            if not errors and abs(charge) > state["vars"]["Q_max"]:
                errors.append(f"charge = {charge!r} C is beyond Q_max = {state['vars']['Q_max']!r} C")
        elif charge is not None:
            errors.append(f"charge = {charge!r} before initialization ends (must be null)")
        return errors

    def _apply_state(self, state: dict) -> None:
        for n, value in state["vars"].items():
            setattr(self, n, value)
        self._t = float(state["t"])
        self._charge = None if state["charge"] is None else float(state["charge"])
        self._dirty = True

    # --- physics calls ------------------------------------------------------------------
    def _q(self) -> float:
        """C: the charge now (the command itself for tau = 0; Q0 before initialization ends)."""
        if self.tau == 0.0:
            return self._values["Q_cmd"]
        return float(self.Q0) if self._charge is None else self._charge

    def _evaluate(self) -> None:
        """Fill self._values from the parameters and inputs; on bad ones keep the last
        valid values and record why in self._input_error."""
        self._dirty = False
        values = {n: getattr(self, n) for n in _PARAMS}
        if parameter_errors(values):
            return  # refused at fmi2ExitInitializationMode; no value before (see _no_value_reason)
        H = (self.HX, self.HY, self.HZ)
        Mq = (self.MqX, self.MqY, self.MqZ)
        if not all(math.isfinite(x) for x in (*H, *Mq)):
            self._reject(f"inputs (HX, HY, HZ) = {H} N.m.s and (MqX, MqY, MqZ) = {Mq} N.m/C must be finite")
            return
        if not norm(H) > 0.0:
            self._reject(f"input angular momentum (HX, HY, HZ) = {H} N.m.s has no direction (norm 0)")
            return
        t_hat = unit_target((self.target_X, self.target_Y, self.target_Z))
        law = control(H, Mq, t_hat, self.Q_max, self.width)
        Q = law.Q_cmd if self.tau == 0.0 else self._q()
        new = {
            "Q": Q,
            "angle": law.angle,
            "Q_cmd": law.Q_cmd,
            "fall_rate": fall_rate(Q, H, Mq, t_hat),
            "fall_rate_max": law.fall_rate_max,
        }
        if not all(math.isfinite(x) for x in new.values()):
            self._reject(f"inputs (HX, HY, HZ) = {H} N.m.s, (MqX, MqY, MqZ) = {Mq} N.m/C overflow the law")
            return
        self._values.update(new)
        self._input_error = ""

    def _reject(self, why: str) -> None:
        if why != self._input_error:
            self.log(why + "; outputs keep their last valid values", Fmi2Status.warning)
        self._input_error = why
