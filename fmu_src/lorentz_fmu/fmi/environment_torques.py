"""EnvironmentTorques: gravity-gradient, residual-dipole, eddy-current, aerodynamic and
solar-pressure torques on the reference drum as an FMI 2.0 CS slave (issue 13).

The orbit, field and epoch parameters are LorentzTorque's (same names, units, defaults and
ranges), so one parameter set binds both units and both see the same sky. Thin by design, like
lorentz_torque: it declares the variables, calls physics/environment_unit.py and stores results;
outputs are direct feedthrough, evaluated lazily for the current time and inputs (feedthrough.py).
"""

import math

from ..physics.environment_unit import (
    ATTITUDE_OUTPUTS,
    ORBIT_OUTPUTS,
    OUTPUTS,
    EnvironmentUnitModel,
)
from ..physics.reference import ENVIRONMENT, PERIOD, EnvironmentParameters
from . import lorentz_torque as lt
from .feedthrough import FeedthroughSlave, input_problem, orbit_unit_parameter_errors
from .variables import Var, flag, out, param

_LT = {v.name: v for v in lt.VARIABLES}
_ORBIT = ("a", "e", "inc", "raan", "argp", "f0", "mu", "orbit_model")
_SKY = (*_ORBIT[:-1], "beta_m", "eta_m0", "B0", "omega_earth", "jd0", "field_model", "nmax", "orbit_model")
_FIELD = (*_ORBIT, "beta_m", "eta_m0", "B0", "omega_earth", "jd0", "field_model", "nmax")
_SUN = (*_ORBIT, "jd0")
_Q = ("q1", "q2", "q3", "q4")
_W = ("wx", "wy", "wz")
_POS = {"min": 0.0, "open_min": True}
_NONNEG = {"min": 0.0}


def _switch(name: str, what: str) -> Var:
    return flag(name, True, f"{what}: true on (default), false off (its outputs are 0)")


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
_PARAMS = {v.name: v for v in VARIABLES if v.causality == "parameter"}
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
    return orbit_unit_parameter_errors(_PARAMS, values)


class EnvironmentTorques(FeedthroughSlave):
    author = "lorentz-fmu"
    description = DESCRIPTION
    VARIABLES = VARIABLES
    NO_INPUT_OUTPUTS = ORBIT_OUTPUTS
    SCALE_HINT = "check a, mu"
    _parameter_errors = staticmethod(parameter_errors)

    @staticmethod
    def _make_model(values: dict) -> EnvironmentUnitModel:
        return EnvironmentUnitModel(EnvironmentParameters(**values))

    def _evaluate(self) -> None:
        env = self._attitude_free("environment")
        if env is None:
            return
        self._values.update(zip(ORBIT_OUTPUTS, self._model.orbit_outputs(env), strict=True))
        why = input_problem(self)
        if why:
            self._reject(why)
            return
        w_B = (self.wx, self.wy, self.wz)
        values = self._model.attitude_outputs(self._unit_quaternion(), w_B, env)
        if not all(math.isfinite(x) for x in values):
            self._reject(f"non-finite torque at t = {self._t!r} s (check the inertia, m_res, k_eddy, cp)")
            return
        self._input_error = ""
        self._values.update(zip(ATTITUDE_OUTPUTS, values, strict=True))
