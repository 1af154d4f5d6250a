"""The LorentzTorque unit's outputs computed straight from the physics modules, to check the
FMU's plumbing (variables, time, feedthrough) against; the physics itself is checked against
independent oracles in test_physics.py."""

import math

import numpy as np
from lorentz_fmu.attitude import dcm
from lorentz_fmu.field import dipole_axis, dipole_field
from lorentz_fmu.fmi.lorentz_torque import VARIABLES
from lorentz_fmu.orbit import Elements, propagate
from lorentz_fmu.torque import charge_moment_torque, report_torque

DEFAULTS = {v.name: v.start for v in VARIABLES if v.causality == "parameter"}
OUTPUTS = [v.name for v in VARIABLES if v.causality == "output"]
INPUTS = [v.name for v in VARIABLES if v.causality == "input"]


def expected_outputs(params: dict, t: float, q, w) -> dict[str, float]:
    p = {**DEFAULTS, **params}
    el = Elements(p["a"], p["e"], p["inc"], p["raan"], p["argp"], p["f0"], p["mu"])
    st = propagate(el, t)
    k_m = dipole_axis(p["beta_m"], p["eta_m0"] + p["omega_earth"] * t)
    B_N = dipole_field(st.i_o, st.r, k_m, p["B0"])
    qn = np.asarray(q, float) / math.sqrt(sum(x * x for x in q))
    A = dcm(tuple(qn))
    if p["torque_model"] == 1:
        M_B = report_torque(A, tuple(w), B_N, st.r, p["Q"], p["d"], p["h"], p["B0"], p["omega_earth"])
    else:
        M_B = charge_moment_torque(
            A,
            tuple(w),
            st.r_N,
            st.v_N,
            B_N,
            p["Q"],
            p["d"],
            p["h"],
            p["omega_earth"],
            (p["cx"], p["cy"], p["cz"]),
        )
    An = np.array(A)
    values = [
        *M_B,
        *(An.T @ M_B),
        *B_N,
        *(An @ B_N),
        float(np.linalg.norm(B_N)),
        *st.r_N,
        *st.v_N,
        st.f,
        st.r,
    ]
    return dict(zip(OUTPUTS, map(float, values), strict=True))


GROUPS = {  # outputs compared relative to the largest magnitude in their group
    "torque": ["Mx", "My", "Mz", "MX", "MY", "MZ"],
    "field": ["BX", "BY", "BZ", "Bx", "By", "Bz", "B"],
    "position": ["X", "Y", "Z", "r"],
    "velocity": ["VX", "VY", "VZ"],
    "anomaly": ["f"],
}


def max_group_error(actual: dict[str, float], expected: dict[str, float]) -> float:
    """1: the largest difference in each output group relative to the group's scale."""
    worst = 0.0
    for names in GROUPS.values():
        scale = max(abs(expected[n]) for n in names) or 1.0
        worst = max(worst, max(abs(actual[n] - expected[n]) for n in names) / scale)
    return worst
