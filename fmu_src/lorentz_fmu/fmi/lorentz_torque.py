"""LorentzTorque: orbit, geomagnetic field and electric torque as an FMI 2.0 CS slave.

Thin by design: it declares the variables, calls the physics and stores results.
Direct feedthrough (fmi/feedthrough.py): outputs are evaluated lazily from the current time,
parameters and inputs, so fmi2GetReal after fmi2SetReal returns the torque for the inputs
just set, without a doStep; after doStep(t, h) they belong to t + h.
"""

import math

from ..physics.constants import R_EARTH
from ..physics.igrf import load_coefficients
from ..physics.reference import PERIOD, TORQUE, TorqueParameters
from ..physics.torque_unit import (
    ATTITUDE_OUTPUTS,
    CHARGE_OUTPUTS,
    ORBIT_OUTPUTS,
    OUTPUTS,
    TorqueUnitModel,
)
from .feedthrough import (
    QUAT_NORM_TOL,
    FeedthroughSlave,
    date_error,
    input_problem,
    orbit_unit_parameter_errors,
    sky_errors,
)
from .variables import Var, flag, inp, out, param

# pythonfmu imports the bundled package once per process, from the first instance's unzipped
# folder, which the importer may delete while later instances run (fmpy's simulate_fmu, the
# driver): read IGRF-14's coefficients now, while the file is there (cached, ~10 ms).
load_coefficients()

_ORBIT = ("a", "e", "inc", "raan", "argp", "f0", "mu", "orbit_model")
_FIELD = (*_ORBIT, "beta_m", "eta_m0", "B0", "omega_earth", "jd0", "field_model", "nmax")
_Q = ("q1", "q2", "q3", "q4")
_W = ("wx", "wy", "wz")
_SHAPE = (*_FIELD, "d", "h", "torque_model", "cx", "cy", "cz")
_TORQUE_INIT = (*_FIELD, "Q", "d", "h", "torque_model", "cx", "cy", "cz", *_Q, *_W, "Q_in")
_MQ_INIT = (*_SHAPE, *_Q, *_W)  # the torque per coulomb: not the charge
_PI = math.pi

# Registration order fixes the value references (index in this list): keep it, append only.
VARIABLES: list[Var] = [
    param("a", "m", TORQUE.a, "Semi-major axis at t = 0", min=R_EARTH),
    param("e", "1", TORQUE.e, "Eccentricity, 0 <= e < 1", min=0.0, max=1.0, open_max=True),
    param("inc", "rad", TORQUE.inc, "Inclination I of the orbit on the equator", min=0.0, max=_PI),
    param("raan", "rad", TORQUE.raan, "Right ascension of the ascending node (Omega)"),
    param("argp", "rad", TORQUE.argp, "Argument of perigee (omega)"),
    param("f0", "rad", TORQUE.f0, "True anomaly at t = 0"),
    param("mu", "m3/s2", TORQUE.mu, "Earth's gravitational parameter", min=0.0, open_min=True),
    param("Q", "C", TORQUE.Q, "Electric charge of the satellite"),
    param("d", "m", TORQUE.d, "Diameter of the charged cylindrical shell (axis on body z)", min=0.0),
    param("h", "m", TORQUE.h, "Length of the charged cylindrical shell", min=0.0),
    param("beta_m", "rad", TORQUE.beta_m, "Tilt of the dipole axis from Z", min=0.0, max=_PI),
    param("eta_m0", "rad", TORQUE.eta_m0, "Right ascension of the geomagnetic equator's node at t = 0"),
    param("B0", "T.m3", TORQUE.B0, "Dipole constant l/(4 pi mu0)", min=0.0, open_min=True),
    param("omega_earth", "rad/s", TORQUE.omega_earth, "Earth's rotation rate (dipole and plasma co-rotate)"),
    Var(
        "torque_model",
        "parameter",
        "",
        "1: the report's model (50)-(52); 2: charge-moment model",
        TORQUE.torque_model,
        type="Integer",
        min=1,
        max=2,
    ),
    param("cx", "m", TORQUE.cx, "Charge centre offset from the centre of mass, body x (model 2)"),
    param("cy", "m", TORQUE.cy, "Charge centre offset from the centre of mass, body y (model 2)"),
    param("cz", "m", TORQUE.cz, "Charge centre offset from the centre of mass, body z (model 2)"),
    inp("q1", "1", 0.0, "Attitude quaternion of B relative to N, vector part x"),
    inp("q2", "1", 0.0, "Attitude quaternion, vector part y"),
    inp("q3", "1", 0.0, "Attitude quaternion, vector part z"),
    inp("q4", "1", 1.0, "Attitude quaternion, scalar part (last)"),
    inp("wx", "rad/s", 0.0, "Body angular rate about body x"),
    inp("wy", "rad/s", 0.0, "Body angular rate about body y"),
    inp("wz", "rad/s", 0.0, "Body angular rate about body z"),
    # (W x v)_x has no W_x: each body component skips its own rate (both models).
    out("Mx", "N.m", "Electric torque, body x", (*_Q, "wy", "wz", "Q_in"), _TORQUE_INIT),
    out("My", "N.m", "Electric torque, body y", (*_Q, "wx", "wz", "Q_in"), _TORQUE_INIT),
    out("Mz", "N.m", "Electric torque, body z", (*_Q, "wx", "wy", "Q_in"), _TORQUE_INIT),
    out("MX", "N.m", "Electric torque in N, X", (*_Q, *_W, "Q_in"), _TORQUE_INIT),
    out("MY", "N.m", "Electric torque in N, Y", (*_Q, *_W, "Q_in"), _TORQUE_INIT),
    out("MZ", "N.m", "Electric torque in N, Z", (*_Q, *_W, "Q_in"), _TORQUE_INIT),
    out("BX", "T", "Geomagnetic field in N, X", (), _FIELD),
    out("BY", "T", "Geomagnetic field in N, Y", (), _FIELD),
    out("BZ", "T", "Geomagnetic field in N, Z", (), _FIELD),
    out("Bx", "T", "Geomagnetic field in B, x", _Q, (*_FIELD, *_Q)),
    out("By", "T", "Geomagnetic field in B, y", _Q, (*_FIELD, *_Q)),
    out("Bz", "T", "Geomagnetic field in B, z", _Q, (*_FIELD, *_Q)),
    out("B", "T", "Geomagnetic field magnitude (45)", (), _FIELD),
    out("X", "m", "Position in N, X", (), _ORBIT),
    out("Y", "m", "Position in N, Y", (), _ORBIT),
    out("Z", "m", "Position in N, Z", (), _ORBIT),
    out("VX", "m/s", "Velocity in N, X", (), _ORBIT),
    out("VY", "m/s", "Velocity in N, Y", (), _ORBIT),
    out("VZ", "m/s", "Velocity in N, Z", (), _ORBIT),
    out("f", "rad", "True anomaly (continuous, not wrapped)", (), _ORBIT),
    out("r", "m", "Geocentric distance", (), _ORBIT),
    # Appended for the real sky (value references above unchanged).
    param("jd0", "d", 2451545.0, "Julian date (UTC) of t = 0; scenarios accept an ISO 8601 date"),
    Var(
        "field_model",
        "parameter",
        "",
        "1: the report's tilted dipole; 2: IGRF-14 to degree nmax; 3: the centred dipole of IGRF-14 at jd0",
        1,
        type="Integer",
        min=1,
        max=3,
    ),
    Var(
        "nmax",
        "parameter",
        "",
        "Degree of the IGRF-14 expansion (field_model 2)",
        13,
        type="Integer",
        min=1,
        max=13,
    ),
    Var(
        "orbit_model",
        "parameter",
        "",
        "1: Kepler; 2: Kepler with the secular J2 drift of the node, the perigee and the mean anomaly",
        1,
        type="Integer",
        min=1,
        max=2,
    ),
    # Appended for charge control (issue 14): the charge as an input, the torque per coulomb.
    inp("Q_in", "C", 0.0, "Electric charge of the satellite as an input (used if charge_from_input)"),
    flag("charge_from_input", False, "true: the torque is the input Q_in's; false: the parameter Q's"),
    out("MqX", "N.m/C", "Torque per coulomb in N, X (M = Q Mq, both models)", (*_Q, *_W), _MQ_INIT),
    out("MqY", "N.m/C", "Torque per coulomb in N, Y", (*_Q, *_W), _MQ_INIT),
    out("MqZ", "N.m/C", "Torque per coulomb in N, Z", (*_Q, *_W), _MQ_INIT),
    out("Mqx", "N.m/C", "Torque per coulomb in B, x", (*_Q, "wy", "wz"), _MQ_INIT),
    out("Mqy", "N.m/C", "Torque per coulomb in B, y", (*_Q, "wx", "wz"), _MQ_INIT),
    out("Mqz", "N.m/C", "Torque per coulomb in B, z", (*_Q, "wx", "wy"), _MQ_INIT),
]
# The charge-control variables (issue 14), which the ChargedSpacecraft table leaves out.
CHARGE_CONTROL_VARIABLES = ("Q_in", "charge_from_input", *CHARGE_OUTPUTS)
_PARAMS = {v.name: v for v in VARIABLES if v.causality == "parameter"}
_MODEL_PARAMS = tuple(n for n in _PARAMS if n != "charge_from_input")  # TorqueParameters' fields
_OUTPUTS = tuple(v.name for v in VARIABLES if v.causality == "output")
assert _OUTPUTS == OUTPUTS, "the FMU's outputs are the pipeline's, in order"
__all__ = ["QUAT_NORM_TOL", "VARIABLES", "LorentzTorque", "date_error", "input_problem", "sky_errors"]

DESCRIPTION = (
    "Orbit (Kepler, optionally with J2's secular drift), geomagnetic field (the report's tilted "
    "dipole, or IGRF-14 at an epoch) and the electric (Lorentz) torque on a charged satellite, "
    "after Bento, Orlando & Zanardi (INPE 2009), as an FMI 2.0 CS unit."
)
DEFAULT_EXPERIMENT = {"startTime": 0.0, "stopTime": PERIOD, "stepSize": 1.0}


def parameter_errors(values: dict[str, float]) -> list[str]:
    """Messages for invalid parameters, one line each (empty if all are valid)."""
    return orbit_unit_parameter_errors(_PARAMS, values)


class LorentzTorque(FeedthroughSlave):
    author = "lorentz-fmu"
    description = DESCRIPTION
    VARIABLES = VARIABLES
    NO_INPUT_OUTPUTS = ORBIT_OUTPUTS
    SCALE_HINT = "check a, mu, B0"
    _parameter_errors = staticmethod(parameter_errors)

    # --- physics calls ------------------------------------------------------------------
    @staticmethod
    def _make_model(values: dict) -> TorqueUnitModel:
        return TorqueUnitModel(TorqueParameters(**{n: values[n] for n in _MODEL_PARAMS}))

    def _evaluate(self) -> None:
        """Fill self._values for the current time and inputs; on bad input keep the last
        valid values and record why in self._input_error."""
        orbit = self._attitude_free("orbit")
        if orbit is None:
            return
        t = self._t
        st, B_N = orbit
        self._values.update(zip(ORBIT_OUTPUTS, self._model.orbit_outputs(st, B_N), strict=True))
        why = self._input_problem()
        if why:
            self._reject(why)
            return
        q_unit = self._unit_quaternion()
        w_B = (self.wx, self.wy, self.wz)
        values, per_coulomb = self._model.attitude_and_charge_outputs(q_unit, w_B, st, B_N, self._charge())
        if not all(math.isfinite(x) for x in (*values, *per_coulomb)):
            self._reject(f"non-finite torque at t = {t!r} s (check {self._charge_name()}, d, h)")
            return
        self._input_error = ""
        self._values.update(zip(ATTITUDE_OUTPUTS, values, strict=True))
        self._values.update(zip(CHARGE_OUTPUTS, per_coulomb, strict=True))

    def _charge(self) -> float | None:
        """C: the charge the torque is evaluated for (None: the parameter Q)."""
        return float(self.Q_in) if self.charge_from_input else None

    def _charge_name(self) -> str:
        return "Q_in" if self.charge_from_input else "Q"

    def _input_problem(self) -> str:
        """Why the current inputs cannot give a torque ("" if they can): the attitude's, and
        the charge input's when the torque uses it."""
        why = input_problem(self)
        if not why and self.charge_from_input and not math.isfinite(self.Q_in):
            why = f"input charge Q_in = {self.Q_in!r} C must be finite (charge_from_input is true)"
        return why
