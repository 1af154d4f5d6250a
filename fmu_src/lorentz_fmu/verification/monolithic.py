"""The coupled equations as one ODE, for reference: attitude (5), (6) with the electric
torque evaluated continuously from the same physics modules, integrated by scipy's DOP853.

No FMU and no communication step: what co-simulation converges to. Needs numpy and scipy
(not part of the FMUs' runtime).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict

import numpy as np
from scipy.integrate import solve_ivp

from ..physics.attitude import STATE_NAMES, euler_rate, quat_rate
from ..physics.reference import AttitudeParameters, TorqueParameters
from ..physics.torque_unit import TorqueUnitModel, torque_parameters

STATE = STATE_NAMES
TORQUE_DEFAULTS = asdict(TorqueParameters())
ATTITUDE_DEFAULTS = asdict(AttitudeParameters())


def torque_function(torque_params: Mapping[str, float]):
    """f(t, q, w_B) -> M_B [N.m]: the LorentzTorque unit's torque as a plain function."""
    return TorqueUnitModel(torque_parameters(dict(torque_params))).torque_function()


def simulate_monolithic(
    t_eval: np.ndarray,
    torque_params: Mapping[str, float] | None = None,
    attitude_params: Mapping[str, float] | None = None,
    rtol: float = 1e-12,
    atol: float = 1e-12,
    torque=None,
    instance: str = "attitude",
) -> np.ndarray:
    """Structured array (time [s], q1..q4 [1], wx, wy, wz [rad/s]) at ``t_eval``, the
    driver's result convention: the state columns named ``<instance>.q1`` ... as the
    attitude FMU's outputs are in a co-simulation result, a row at the start time.

    Parameters use the FMUs' names and defaults (the reference scenario's records in
    ``physics.reference``); the start time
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
    columns = [f"{instance}.{n}" for n in STATE]
    out = np.zeros(len(t_eval), dtype=[("time", float)] + [(c, float) for c in columns])
    out["time"] = sol.t
    for i, column in enumerate(columns):
        out[column] = sol.y[i]
    return out
