"""physics/sky.py: the model switches a unit will call, against the functions they select."""

import math

import pytest
from lorentz_fmu.physics import epoch, field, igrf, sky
from lorentz_fmu.physics.constants import B0_DIPOLE, DEG, OMEGA_EARTH
from lorentz_fmu.physics.orbit import Elements, propagate
from lorentz_fmu.physics.orbit_j2 import j2_rates

EL = Elements(7128137.0, 0.001, 25 * DEG, 30 * DEG, 40 * DEG, 10 * DEG)
JD0 = epoch.jd_from_iso("2026-12-13T00:00:00Z")


@pytest.mark.parametrize(
    "kwargs, pattern",
    [
        ({"field_model": 4}, r"field_model = 4 is outside the valid range 1-3"),
        ({"orbit_model": 0}, r"orbit_model = 0 is outside the valid range 1-2"),
        ({"nmax": 14}, r"nmax = 14 is outside the valid range 1-13"),
        ({"field_model": 2, "jd0": 2470000.5}, r"jd0: 2470000.5 \(2050-07-13.*1900-01-01 to 2030-01-01"),
        ({"field_model": 3, "jd0": 0.0}, r"jd0: 0.0 \(not a date of the years 1-9999\) .*valid range"),
        ({"field_model": 2, "jd0": math.nan}, r"jd0: nan .*valid range"),
    ],
)
def test_bad_parameters_name_themselves(kwargs, pattern):
    args = {"jd0": JD0, "field_model": 1, "nmax": 13, "orbit_model": 1, **kwargs}
    with pytest.raises(ValueError, match=pattern):
        sky.check_sky_parameters(**args)


def test_the_report_dipole_needs_no_date():
    sky.check_sky_parameters(0.0, 1, 13, 2)  # jd0 unused by field_model 1


def test_field_models_select_their_fields():
    st = propagate(EL, 1234.0)
    report = (B0_DIPOLE, 11.5 * DEG, 0.0)
    args = (st, 1234.0, JD0, 13)
    b1 = sky.field_N_of(1, *args, *sky.dipole_of(1, JD0, *report), OMEGA_EARTH)
    k_m = field.dipole_axis(11.5 * DEG, 0.0 + OMEGA_EARTH * 1234.0)
    assert b1 == field.dipole_field(st.i_o, st.r, k_m, B0_DIPOLE)
    b2 = sky.field_N_of(2, *args, *sky.dipole_of(2, JD0, *report), OMEGA_EARTH)
    assert b2 == igrf.field_N(st.r_N, JD0, 1234.0, 13)
    b3 = sky.field_N_of(3, *args, *sky.dipole_of(3, JD0, *report), OMEGA_EARTH)
    assert b3 == pytest.approx(igrf.field_N(st.r_N, JD0, 1234.0, 1), rel=1e-7)  # degree 1 = centred dipole
    # and the three differ by what the models differ by: tens of percent here
    assert math.dist(b1, b2) > 0.05 * math.hypot(*b2) and math.dist(b3, b2) > 0.05 * math.hypot(*b2)


def test_orbit_models():
    assert sky.propagate_of(1, EL, 86400.0) == propagate(EL, 86400.0)
    st = sky.propagate_of(2, EL, 86400.0)
    # the node has turned by dΩ/dt times a day (−6.12°): k_o = (sin I sin Ω, −sin I cos Ω, cos I)
    h = (
        st.r_N[1] * st.v_N[2] - st.r_N[2] * st.v_N[1],
        st.r_N[2] * st.v_N[0] - st.r_N[0] * st.v_N[2],
        st.r_N[0] * st.v_N[1] - st.r_N[1] * st.v_N[0],
    )
    raan = math.atan2(h[0], -h[1])
    expected = EL.raan + j2_rates(EL.a, EL.e, EL.inc, EL.mu).raan_dot * 86400.0
    assert raan == pytest.approx(expected, abs=1e-9)
