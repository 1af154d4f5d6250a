"""The coupled equations as one ODE, for reference: attitude (5), (6) with the electric
torque evaluated continuously from the same physics modules, integrated by scipy's DOP853.

No FMU and no communication step: what co-simulation converges to. Needs numpy and scipy
(not part of the FMUs' runtime).
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np
from scipy.integrate import solve_ivp

from .attitude import STATE_NAMES, dcm, euler_rate, quat_rate
from .field import dipole_axis, dipole_field, eta_m_at
from .fmi.lorentz_torque import VARIABLES as TORQUE_VARIABLES
from .fmi.rigid_body_attitude import VARIABLES as ATTITUDE_VARIABLES
from .orbit import Elements, initial_mean_anomaly, propagate
from .torque import charge_moment_torque, report_torque

STATE = STATE_NAMES
TORQUE_DEFAULTS = {v.name: v.start for v in TORQUE_VARIABLES if v.causality == "parameter"}
ATTITUDE_DEFAULTS = {v.name: v.start for v in ATTITUDE_VARIABLES if v.causality == "parameter"}


def torque_function(torque_params: Mapping[str, float]):
    """f(t, q, w_B) -> M_B [N.m]: the LorentzTorque unit's torque as a plain function."""
    p = {**TORQUE_DEFAULTS, **torque_params}
    el = Elements(p["a"], p["e"], p["inc"], p["raan"], p["argp"], p["f0"], p["mu"])
    M0 = initial_mean_anomaly(el)
    offset = (p["cx"], p["cy"], p["cz"])

    def torque(t: float, q, w_B) -> tuple[float, float, float]:
        st = propagate(el, t, M0)
        B_N = dipole_field(
            st.i_o, st.r, dipole_axis(p["beta_m"], eta_m_at(p["eta_m0"], p["omega_earth"], t)), p["B0"]
        )
        n = math.sqrt(q[0] ** 2 + q[1] ** 2 + q[2] ** 2 + q[3] ** 2)
        A = dcm((q[0] / n, q[1] / n, q[2] / n, q[3] / n))
        if p["torque_model"] == 1:
            return report_torque(A, w_B, B_N, st.r, p["Q"], p["d"], p["h"], p["B0"], p["omega_earth"])
        return charge_moment_torque(
            A, w_B, st.r_N, st.v_N, B_N, p["Q"], p["d"], p["h"], p["omega_earth"], offset
        )

    return torque


def simulate_monolithic(
    t_eval: np.ndarray,
    torque_params: Mapping[str, float] | None = None,
    attitude_params: Mapping[str, float] | None = None,
    rtol: float = 1e-12,
    atol: float = 1e-12,
    torque=None,
) -> np.ndarray:
    """Structured array (time [s], q1..q4 [1], wx, wy, wz [rad/s]) at ``t_eval``.

    Parameters use the FMUs' names and defaults (the reference scenario); the start time
    is ``t_eval[0]``. ``torque(t, q, w_B) -> M_B`` [N.m] replaces the electric torque.
    """
    a = {**ATTITUDE_DEFAULTS, **(attitude_params or {})}
    inertia = (a["Ix"], a["Iy"], a["Iz"])
    torque = torque or torque_function(torque_params or {})
    q0 = np.array([a["q1_0"], a["q2_0"], a["q3_0"], a["q4_0"]], float)
    y0 = np.concatenate([q0 / np.linalg.norm(q0), [a["wx_0"], a["wy_0"], a["wz_0"]]])

    def rhs(t, y):
        q, w = tuple(y[:4]), tuple(y[4:])
        return (*quat_rate(q, w), *euler_rate(w, torque(t, q, w), inertia))

    t_eval = np.asarray(t_eval, float)
    sol = solve_ivp(rhs, (t_eval[0], t_eval[-1]), y0, method="DOP853", rtol=rtol, atol=atol, t_eval=t_eval)
    if not sol.success:
        raise RuntimeError(f"monolithic reference failed: {sol.message}")
    out = np.zeros(len(t_eval), dtype=[("time", float)] + [(n, float) for n in STATE])
    out["time"] = sol.t
    for i, name in enumerate(STATE):
        out[name] = sol.y[i]
    return out
