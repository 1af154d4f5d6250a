"""EnvironmentTorques: gravity-gradient, residual-dipole, eddy-current, aerodynamic and
solar-pressure torques on the reference drum as an FMI 2.0 CS slave (issue 13).

The orbit, field and epoch parameters are LorentzTorque's (same names, units, defaults and
ranges), so one parameter set binds both units and both see the same sky. Thin by design, like
lorentz_torque: it declares the variables, calls physics/environment_unit.py and stores results;
outputs are direct feedthrough, evaluated lazily for the current time and inputs.
"""

import math

from pythonfmu.enums import Fmi2Status

from ..physics.environment_unit import (
    ATTITUDE_OUTPUTS,
    ORBIT_OUTPUTS,
    OUTPUTS,
    SWITCHES,
    EnvironmentUnitModel,
)
from ..physics.reference import ENVIRONMENT, PERIOD, EnvironmentParameters
from . import lorentz_torque as lt
from .guard import GuardedSlave, Mode, finite_number, vars_errors
from .variables import Var, check_range, out, param, register

_LT = {v.name: v for v in lt.VARIABLES}
_SKY = ("a", "e", "inc", "raan", "argp", "f0", "mu", "beta_m", "eta_m0", "B0", "omega_earth")
_SKY += ("jd0", "field_model", "nmax", "orbit_model")
_ORBIT = ("a", "e", "inc", "raan", "argp", "f0", "mu", "orbit_model")
_FIELD = (*_ORBIT, "beta_m", "eta_m0", "B0", "omega_earth", "jd0", "field_model", "nmax")
_SUN = (*_ORBIT, "jd0")
_Q = ("q1", "q2", "q3", "q4")
_W = ("wx", "wy", "wz")
_POS = {"min": 0.0, "open_min": True}
_NONNEG = {"min": 0.0}


def _switch(name: str, what: str) -> Var:
    # Integer 0/1 until the Boolean support of branch wip-bool is merged; then type="Boolean".
    return Var(
        name, "parameter", "", f"{what}: 1 on (default), 0 off (output zero)", 1, type="Integer", min=0, max=1
    )


# What each torque depends on beyond the attitude: (parameters, inputs) at initialization.
_GG = (*_ORBIT, "Ix", "Iy", "Iz", "gravity_gradient")
_MAG = (*_FIELD, "m_res_x", "m_res_y", "m_res_z", "residual_dipole")
_EDDY = (*_FIELD, "k_eddy", "eddy_current")
_AERO = (*_ORBIT, "omega_earth", "d", "h", "CD", "cp_x", "cp_y", "cp_z", "aerodynamic")
_SRP = (*_SUN, "d", "h", "CR", "cp_x", "cp_y", "cp_z", "solar_pressure")
_ALL = tuple(dict.fromkeys((*_GG, *_MAG, *_EDDY, *_AERO, *_SRP)))


def _torque_outputs(key: str, what: str, params: tuple[str, ...], rates: bool) -> list[Var]:
    ins = (*_Q, *_W) if rates else _Q
    return [out(f"M{key}{ax}", "N.m", f"{what} torque in N, {ax}", ins, (*params, *ins)) for ax in "XYZ"]


# Registration order fixes the value references (index in this list): keep it, append only.
VARIABLES: list[Var] = [
    *(_LT[n] for n in _SKY),  # LorentzTorque's own declarations: same units, defaults, ranges
    _LT["d"],
    _LT["h"],
    param("Ix", "kg.m2", ENVIRONMENT.Ix, "Principal moment of inertia about body x", **_POS),
    param("Iy", "kg.m2", ENVIRONMENT.Iy, "Principal moment of inertia about body y", **_POS),
    param("Iz", "kg.m2", ENVIRONMENT.Iz, "Principal moment of inertia about body z", **_POS),
    param("m_res_x", "A.m2", ENVIRONMENT.m_res_x, "Residual magnetic dipole, body x"),
    param("m_res_y", "A.m2", ENVIRONMENT.m_res_y, "Residual magnetic dipole, body y"),
    param("m_res_z", "A.m2", ENVIRONMENT.m_res_z, "Residual magnetic dipole, body z"),
    param(
        "k_eddy",
        "N.m.s/T2",
        ENVIRONMENT.k_eddy,
        "Eddy-current coefficient k_e, M = k_e (W x B) x B",
        **_NONNEG,
    ),
    param("CD", "1", ENVIRONMENT.CD, "Drag coefficient", **_NONNEG),
    param("CR", "1", ENVIRONMENT.CR, "Solar radiation pressure coefficient, 0 <= CR <= 2", min=0.0, max=2.0),
    param("cp_x", "m", ENVIRONMENT.cp_x, "Centre of pressure from the centre of mass, body x"),
    param("cp_y", "m", ENVIRONMENT.cp_y, "Centre of pressure from the centre of mass, body y"),
    param("cp_z", "m", ENVIRONMENT.cp_z, "Centre of pressure from the centre of mass, body z"),
    _switch("gravity_gradient", "Gravity-gradient torque"),
    _switch("residual_dipole", "Residual-dipole torque"),
    _switch("eddy_current", "Eddy-current torque"),
    _switch("aerodynamic", "Aerodynamic torque"),
    _switch("solar_pressure", "Solar radiation pressure torque"),
    *(_LT[n] for n in (*_Q, *_W)),
    *_torque_outputs("gg", "Gravity-gradient", _GG, False),
    *_torque_outputs("mag", "Residual-dipole", _MAG, False),
    *_torque_outputs("eddy", "Eddy-current", _EDDY, True),
    *_torque_outputs("aero", "Aerodynamic", _AERO, False),
    *_torque_outputs("srp", "Solar radiation pressure", _SRP, False),
    *(
        out(f"M{ax}", "N.m", f"Sum of the environment torques in N, {ax}", (*_Q, *_W), (*_ALL, *_Q, *_W))
        for ax in "XYZ"
    ),
    *(
        out(f"M{ax}", "N.m", f"Sum of the environment torques in B, {ax}", (*_Q, *_W), (*_ALL, *_Q, *_W))
        for ax in "xyz"
    ),
    out("rho", "kg/m3", "Atmospheric density (Vallado Table 8-4)", (), _ORBIT),
    out("sunX", "1", "Unit vector from the satellite to the Sun in N, X", (), _SUN),
    out("sunY", "1", "Unit vector from the satellite to the Sun in N, Y", (), _SUN),
    out("sunZ", "1", "Unit vector from the satellite to the Sun in N, Z", (), _SUN),
    out("illumination", "1", "1 lit, 0 in the Earth's cylindrical shadow", (), _SUN),
]
_STATE_VARS = tuple(v.name for v in VARIABLES if v.causality != "output")
_PARAMS = {v.name: v for v in VARIABLES if v.causality == "parameter"}
_INPUTS = frozenset(v.name for v in VARIABLES if v.causality == "input")
_OUTPUTS = tuple(v.name for v in VARIABLES if v.causality == "output")
assert _OUTPUTS == OUTPUTS, "the FMU's outputs are the pipeline's, in order"
assert set(_PARAMS) == set(EnvironmentParameters.__dataclass_fields__), "one parameter record"

DESCRIPTION = (
    "Gravity-gradient, residual-dipole, eddy-current, aerodynamic (exponential atmosphere, "
    "co-rotating) and solar-pressure (Astronomical Almanac Sun, cylindrical shadow) torques on a "
    "drum satellite, with LorentzTorque's orbit, field and epoch, as an FMI 2.0 CS unit."
)
DEFAULT_EXPERIMENT = {"startTime": 0.0, "stopTime": PERIOD, "stepSize": 1.0}


def parameter_errors(values: dict[str, float]) -> list[str]:
    """Messages for invalid parameters, one line each (empty if all are valid)."""
    errors = [m for name, v in _PARAMS.items() if (m := check_range(v, values[name]))]
    return errors or lt.sky_errors(values)


def _record(slave) -> EnvironmentParameters:
    """The parameters of ``slave`` as the physics' record (switches as bool)."""
    values = {n: getattr(slave, n) for n in _PARAMS}
    values.update({s: bool(values[s]) for s in SWITCHES})
    return EnvironmentParameters(**values)


class EnvironmentTorques(GuardedSlave):
    author = "lorentz-fmu"
    description = DESCRIPTION

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        for v in VARIABLES:
            if v.causality != "output":
                setattr(self, v.name, v.start)
        # NaN until a valid evaluation: the guard refuses to report a value never computed.
        self._values = dict.fromkeys(_OUTPUTS, math.nan)
        self._dirty = True  # outputs must be re-evaluated
        self._params_changed = True
        self._valid = False  # parameters checked and good
        self._env_t: float | None = None
        self._stop_time: float | None = None  # s, from fmi2SetupExperiment
        self._input_error = ""
        self._warned_norm = False
        register(self, VARIABLES, self._getter, self._setter)

    # --- FMI seam -----------------------------------------------------------------------
    def _getter(self, name: str):
        if name not in self._values:
            return lambda: getattr(self, name)

        def get() -> float:
            if self._dirty:
                self._evaluate()
            return self._values[name]

        return get

    def _setter(self, name: str):
        is_input = name in _INPUTS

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
            # Under IGRF every time of the run must be inside its years (lorentz_torque's rule).
            times = {"startTime": self._t} | (
                {} if self._stop_time is None else {"stopTime": self._stop_time}
            )
            errors += [
                m for what, t in times.items() if (m := lt.date_error(self.jd0, self.field_model, t, what))
            ]
        if not errors:
            self._evaluate()
            bad = [n for n in ORBIT_OUTPUTS if not math.isfinite(self._values[n])]
            if bad:
                errors.append(
                    f"the parameters give a non-finite {', '.join(bad)} at t = {self._t!r} s "
                    "(check a, mu: they are too large for double precision)"
                )
        if errors:
            self.refuse("fmi2ExitInitializationMode", errors)

    def _do_step(self, current_time: float, step_size: float) -> bool:
        if self._dirty:  # the master set inputs without reading the outputs: check them now
            self._evaluate()
        if self._input_error:
            self.log(f"doStep at t = {current_time!r} s discarded: {self._input_error}", Fmi2Status.discard)
            return False
        why = lt.date_error(self.jd0, self.field_model, current_time + step_size, "t")
        if why:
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
            "vars": {n: getattr(self, n) for n in _STATE_VARS},
        }

    def _state_errors(self, state: dict) -> list[str]:
        errors = vars_errors(state["vars"], VARIABLES, _STATE_VARS)
        if not finite_number(state["t"]):
            errors.append(f"t = {state['t']!r} s is not a finite time")
        if type(state["warned_norm"]) is not bool:
            errors.append(f"warned_norm = {state['warned_norm']!r} is not a Boolean")
        if not errors and state["mode"] >= Mode.STEP_COMPLETE:
            values = {n: state["vars"][n] for n in _PARAMS}
            errors += parameter_errors(values)
            if not errors and (why := lt.date_error(values["jd0"], values["field_model"], state["t"], "t")):
                errors.append(why)
        return errors

    def _apply_state(self, state: dict) -> None:
        values = state["vars"]
        if any(getattr(self, n) != values[n] for n in _PARAMS):
            self._params_changed = True
        for n, value in values.items():
            setattr(self, n, value)
        self._t = float(state["t"])
        self._warned_norm = state["warned_norm"]
        self._dirty = True

    # --- physics calls ------------------------------------------------------------------
    def _check_parameters(self) -> list[str]:
        errors = parameter_errors({n: getattr(self, n) for n in _PARAMS})
        self._valid = not errors
        if self._valid:
            self._model = EnvironmentUnitModel(_record(self))
        self._params_changed = False
        self._env_t = None
        return errors

    def _evaluate(self) -> None:
        """Fill self._values for the current time and inputs; on bad input keep the last
        valid values and record why in self._input_error."""
        if self._params_changed:
            self._check_parameters()
        self._dirty = False
        if not self._valid:
            return
        t = self._t
        if self._env_t != t:
            try:
                self._env = self._model.environment(t)
            except ValueError as exc:  # IGRF-14 outside its years (field_model 2): no value at t
                self._values.update(dict.fromkeys(_OUTPUTS, math.nan))
                self._reject(str(exc))
                return
            self._env_t = t
        self._values.update(zip(ORBIT_OUTPUTS, self._model.orbit_outputs(self._env), strict=True))
        why = lt.input_problem(self)
        if why:
            self._reject(why)
            return
        q = (self.q1, self.q2, self.q3, self.q4)
        qn = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
        if abs(qn - 1.0) > lt.QUAT_NORM_TOL and not self._warned_norm:
            self._warned_norm = True
            self.log(
                f"input quaternion norm {qn!r} is off 1 by more than {lt.QUAT_NORM_TOL:g}; "
                "it is normalized (logged once)",
                Fmi2Status.warning,
            )
        q_unit = (q[0] / qn, q[1] / qn, q[2] / qn, q[3] / qn)
        values = self._model.attitude_outputs(q_unit, (self.wx, self.wy, self.wz), self._env)
        if not all(math.isfinite(x) for x in values):
            self._reject(f"non-finite torque at t = {t!r} s (check the inertia, m_res, k_eddy, cp)")
            return
        self._input_error = ""
        self._values.update(zip(ATTITUDE_OUTPUTS, values, strict=True))

    def _reject(self, why: str) -> None:
        if why != self._input_error:
            self.log(why + "; outputs keep their last valid values", Fmi2Status.warning)
        self._input_error = why
