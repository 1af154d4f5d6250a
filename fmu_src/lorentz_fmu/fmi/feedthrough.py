"""The pythonfmu slave of a direct-feedthrough unit on LorentzTorque's orbit and sky: outputs
are functions of the parameters, the time and the attitude inputs (q1..q4, wx..wz), evaluated
lazily, so that fmi2GetReal after fmi2SetReal answers for the inputs just set, without a
doStep; after doStep(t, h) they belong to t + h. LorentzTorque and EnvironmentTorques are two.

A subclass sets ``VARIABLES`` (its table), ``NO_INPUT_OUTPUTS`` (the outputs that need no
input, checked finite at initialization) and ``SCALE_HINT`` (the parameters to blame if they
are not), and implements ``_parameter_errors``, ``_make_model`` and ``_evaluate``.
Standard library only (besides pythonfmu).
"""

import math
from typing import ClassVar

from pythonfmu.enums import Fmi2Status

from ..physics import sky
from ..physics.constants import R_EARTH
from ..physics.epoch import SECONDS_PER_DAY
from ..physics.igrf import check_jd
from .guard import GuardedSlave, Mode, finite_number, vars_errors
from .variables import Var, check_range, register

QUAT_NORM_TOL = 1e-6  # 1, input quaternions farther than this from unit norm are logged


def date_error(jd0: float, field_model: int, t: float, what: str) -> str:
    """Why IGRF-14 cannot be evaluated at t [s] after jd0 [d] ("" if it can, or if the field
    model does not evaluate the coefficients after t = 0: only field_model 2 does)."""
    if field_model != 2:
        return ""
    try:
        check_jd(jd0 + t / SECONDS_PER_DAY, what=f"jd0 + {what} ({what} = {t!r} s)")
    except ValueError as exc:
        return str(exc)
    return ""


def sky_errors(values: dict[str, float]) -> list[str]:
    """Messages for the orbit and sky parameters that are each in range but wrong together
    (the perigee under the Earth, jd0 outside IGRF-14 for the field models that use it);
    shared by every unit with LorentzTorque's orbit parameters."""
    errors = []
    a, e = values["a"], values["e"]
    if a * (1.0 - e) < R_EARTH:
        errors.append(
            f"parameters a = {a!r} m and e = {e!r} put the perigee a(1 - e) = {a * (1 - e):.1f} m "
            f"below the Earth's equatorial radius (valid: a(1 - e) >= {R_EARTH:.0f} m)"
        )
    if not errors:
        # jd0 inside IGRF-14's years when a field model uses the date; the models are Integer
        # variables, whole numbers by now (check_range and the FMU-state check)
        models = (int(values["field_model"]), int(values["nmax"]), int(values["orbit_model"]))
        try:
            sky.check_sky_parameters(values["jd0"], *models)
        except ValueError as exc:
            errors.append(f"parameter {exc}")
    return errors


def orbit_unit_parameter_errors(params: dict[str, Var], values: dict[str, float]) -> list[str]:
    """Messages for invalid ``values`` of a unit's parameters ``params`` (name -> Var), one
    line each: every range first, then, if all are in range, :func:`sky_errors`."""
    errors = [m for name, v in params.items() if (m := check_range(v, values[name]))]
    return errors or sky_errors(values)


def input_problem(slave) -> str:
    """Why the slave's inputs q1..q4, wx..wz cannot give a torque ("" if they can)."""
    q = (slave.q1, slave.q2, slave.q3, slave.q4)
    qn = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    if not (math.isfinite(qn) and qn > 0.0):
        return f"input quaternion (q1, q2, q3, q4) = {q} has norm {qn!r}; it must be finite and non-zero"
    if not (math.isfinite(slave.wx) and math.isfinite(slave.wy) and math.isfinite(slave.wz)):
        return f"input body rates (wx, wy, wz) = {(slave.wx, slave.wy, slave.wz)} rad/s must be finite"
    return ""


class FeedthroughSlave(GuardedSlave):
    """The FMI seam, the life cycle and the FMU state of a lazily evaluated unit."""

    VARIABLES: ClassVar[list[Var]] = []
    NO_INPUT_OUTPUTS: ClassVar[tuple[str, ...]] = ()
    SCALE_HINT: ClassVar[str] = ""  # e.g. "check a, mu, B0"

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        table = cls.VARIABLES
        cls._STATE_VARS = tuple(v.name for v in table if v.causality != "output")
        cls._PARAMS = {v.name: v for v in table if v.causality == "parameter"}
        cls._INPUTS = frozenset(v.name for v in table if v.causality == "input")
        cls._OUTPUTS = tuple(v.name for v in table if v.causality == "output")

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self._set_start_values(self.VARIABLES)
        # NaN until a valid evaluation: the guard refuses to report a value never computed.
        self._values = dict.fromkeys(self._OUTPUTS, math.nan)
        self._dirty = True  # outputs must be re-evaluated
        self._params_changed = True
        self._valid = False  # parameters checked and good
        self._stop_time: float | None = None  # s, from fmi2SetupExperiment
        self._input_error = ""
        self._warned_norm = False
        self._cache_key: tuple | None = None  # (t, model) of the attitude-free part in _cache
        register(self, self.VARIABLES, self._lazy_getter, self._setter)

    # --- for subclasses -----------------------------------------------------------------
    @staticmethod
    def _parameter_errors(values: dict) -> list[str]:
        """Messages for invalid parameters ``values`` (name -> value), one line each."""
        raise NotImplementedError

    @staticmethod
    def _make_model(values: dict):
        """The unit's physics model for the checked parameters ``values`` (name -> value)."""
        raise NotImplementedError

    def _check_parameters(self) -> list[str]:
        """Check the present parameters, set self._valid and, if valid, a new self._model."""
        values = {n: getattr(self, n) for n in self._PARAMS}
        errors = self._parameter_errors(values)
        self._valid = not errors
        if self._valid:
            self._model = self._make_model(values)
        self._params_changed = False
        return errors

    def _evaluate(self) -> None:
        """Fill self._values for the current time and inputs (start with
        :meth:`_attitude_free`); on bad input keep the last valid values and record why
        (:meth:`_reject`)."""
        raise NotImplementedError

    # --- FMI seam -----------------------------------------------------------------------
    def _setter(self, name: str):
        is_input = name in self._INPUTS

        def set_(value) -> None:
            setattr(self, name, value)
            self._dirty = True
            if not is_input:
                self._params_changed = True

        return set_

    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        super().setup_experiment(start_time, stop_time, tolerance)
        self._stop_time = None if stop_time is None else float(stop_time)
        self._dirty = True

    def _exit_initialization(self) -> None:
        errors = self._check_parameters()
        if not errors:
            # Under IGRF every time of the run must be inside its years: the start and, if the
            # importer gave one, the stop (a later step beyond them is a Discard, _do_step).
            times = {"startTime": self._t} | (
                {} if self._stop_time is None else {"stopTime": self._stop_time}
            )
            errors += [
                m for what, t in times.items() if (m := date_error(self.jd0, self.field_model, t, what))
            ]
        if not errors:
            # The parameters' scale can overflow the field or the orbit (e.g. B0 = 1e308).
            self._evaluate()
            bad = [n for n in self.NO_INPUT_OUTPUTS if not math.isfinite(self._values[n])]
            if bad:
                errors.append(
                    f"the parameters give a non-finite {', '.join(bad)} at t = {self._t!r} s "
                    f"({self.SCALE_HINT}: they are too large for double precision)"
                )
        if errors:
            self.refuse("fmi2ExitInitializationMode", errors)

    def _do_step(self, current_time: float, step_size: float) -> bool:
        if self._dirty:  # the master set inputs without reading the outputs: check them now
            self._evaluate()
        if self._input_error:
            self.log(f"doStep at t = {current_time!r} s discarded: {self._input_error}", Fmi2Status.discard)
            return False
        why = date_error(self.jd0, self.field_model, current_time + step_size, "t")
        if why:  # the outputs at t + h would need IGRF beyond its years
            self.log(
                f"doStep at t = {current_time!r} s, h = {step_size!r} s discarded: {why}", Fmi2Status.discard
            )
            return False
        self._t = current_time + step_size
        self._dirty = True
        return True

    def _no_value_reason(self) -> str:
        if not self._valid:
            return "; ".join(self._check_parameters())
        return self._input_error

    def _state(self) -> dict:
        return {
            "t": self._t,
            "warned_norm": self._warned_norm,
            "vars": {n: getattr(self, n) for n in self._STATE_VARS},
        }

    def _state_errors(self, state: dict) -> list[str]:
        errors = vars_errors(state["vars"], self.VARIABLES, self._STATE_VARS)
        if not finite_number(state["t"]):
            errors.append(f"t = {state['t']!r} s is not a finite time")
        if type(state["warned_norm"]) is not bool:
            errors.append(f"warned_norm = {state['warned_norm']!r} is not a Boolean")
        if not errors and state["mode"] >= Mode.STEP_COMPLETE:
            values = {n: state["vars"][n] for n in self._PARAMS}
            errors += self._parameter_errors(values)
            if not errors and (why := date_error(values["jd0"], values["field_model"], state["t"], "t")):
                errors.append(why)
        return errors

    def _apply_state(self, state: dict) -> None:
        values = state["vars"]
        # A rollback restores the same parameters: keep the checked model and its caches.
        if any(getattr(self, n) != values[n] for n in self._PARAMS):
            self._params_changed = True
        for n, value in values.items():
            setattr(self, n, value)
        self._t = float(state["t"])
        self._warned_norm = state["warned_norm"]
        self._dirty = True

    # --- helpers for _evaluate ------------------------------------------------------------
    def _attitude_free(self, method: str):
        """What the outputs need at the current time t besides the inputs, the model's
        ``method``(t), kept until the time or the checked model changes (a rollback keeps
        both). None if the parameters are invalid, or if the method raises ValueError (IGRF-14
        outside its years: every output becomes NaN and the reason is recorded)."""
        if self._params_changed:
            self._check_parameters()
        self._dirty = False
        if not self._valid:
            return None
        key = (self._t, self._model)
        if self._cache_key is None or self._cache_key[0] != key[0] or self._cache_key[1] is not key[1]:
            try:
                self._cache = getattr(self._model, method)(self._t)
            except ValueError as exc:
                self._values.update(dict.fromkeys(self._OUTPUTS, math.nan))
                self._reject(str(exc))
                return None
            self._cache_key = key
        return self._cache

    def _unit_quaternion(self) -> tuple[float, float, float, float]:
        """1: the input quaternion normalized (its norm finite and non-zero: check
        :func:`input_problem` first); a norm off 1 by more than QUAT_NORM_TOL is logged once."""
        q = (self.q1, self.q2, self.q3, self.q4)
        qn = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
        if abs(qn - 1.0) > QUAT_NORM_TOL and not self._warned_norm:
            self._warned_norm = True
            self.log(
                f"input quaternion norm {qn!r} is off 1 by more than {QUAT_NORM_TOL:g}; "
                "it is normalized (logged once)",
                Fmi2Status.warning,
            )
        return (q[0] / qn, q[1] / qn, q[2] / qn, q[3] / qn)

    def _reject(self, why: str) -> None:
        if why != self._input_error:
            self.log(why + "; outputs keep their last valid values", Fmi2Status.warning)
        self._input_error = why
