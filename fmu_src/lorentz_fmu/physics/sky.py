"""The choice of field and orbit model (issue 12) for a unit: the parameters jd0, field_model,
nmax and orbit_model checked at initialization, and the field and orbit they select.

Standard library only: this module ships inside the FMUs.

field_model: 1 = the report's tilted dipole (B0, beta_m, eta_m0 as given; jd0 unused),
2 = IGRF-14 to degree nmax at jd0 + t, 3 = IGRF-14's centred dipole of jd0 (B0, beta_m, eta_m0
replaced by :func:`igrf.dipole_parameters`). orbit_model: 1 = Kepler, 2 = Kepler with J2's
secular drift, the elements taken as mean elements.
"""

from .field import dipole_axis, dipole_field, eta_m_at
from .igrf import NMAX, check_jd, dipole_parameters, field_N
from .orbit import Elements, OrbitState, propagate
from .orbit_j2 import propagate_j2
from .vec import Vec3

FIELD_MODELS = {1: "tilted dipole (report)", 2: "IGRF-14", 3: "IGRF-14 centred dipole of jd0"}
ORBIT_MODELS = {1: "Kepler", 2: "Kepler with J2 secular drift"}


def check_sky_parameters(jd0: float, field_model: int, nmax: int, orbit_model: int) -> None:
    """Raise ValueError naming the parameter, its value and the valid range: field_model 1-3,
    orbit_model 1-2, nmax 1-13, and jd0 [d] inside IGRF-14 (1900-2030) when a field model uses it."""
    if field_model not in FIELD_MODELS:
        raise ValueError(f"field_model = {field_model!r} is outside the valid range 1-3 ({FIELD_MODELS})")
    if orbit_model not in ORBIT_MODELS:
        raise ValueError(f"orbit_model = {orbit_model!r} is outside the valid range 1-2 ({ORBIT_MODELS})")
    if not (isinstance(nmax, int) and 1 <= nmax <= NMAX):
        raise ValueError(f"nmax = {nmax!r} is outside the valid range 1-{NMAX}")
    if field_model != 1:
        check_jd(jd0)


def dipole_of(
    field_model: int, jd0: float, B0: float, beta_m: float, eta_m0: float
) -> tuple[float, float, float]:
    """(B0 [T·m³], beta_m [rad], eta_m0 [rad]) of the dipole to use: the epoch's for field_model 3,
    those given otherwise (with field_model 2 they still scale the report torque's D, (52))."""
    return dipole_parameters(jd0) if field_model == 3 else (B0, beta_m, eta_m0)


def field_N_of(
    field_model: int,
    st: OrbitState,
    t: float,
    jd0: float,
    nmax: int,
    B0: float,
    beta_m: float,
    eta_m0: float,
    omega_earth: float,
) -> Vec3:
    """T: B in N at the orbit state st at t [s]. For field_models 1 and 3, pass the dipole of
    :func:`dipole_of`; for 2, IGRF-14 at jd0 + t to degree nmax."""
    if field_model == 2:
        return field_N(st.r_N, jd0, t, nmax)
    k_m = dipole_axis(beta_m, eta_m_at(eta_m0, omega_earth, t))
    return dipole_field(st.i_o, st.r, k_m, B0)


def propagate_of(orbit_model: int, el: Elements, t: float, M0: float | None = None) -> OrbitState:
    """The orbit state in N at t [s]: Kepler (1) or Kepler with J2's secular drift (2)."""
    return propagate_j2(el, t, M0) if orbit_model == 2 else propagate(el, t, M0)
