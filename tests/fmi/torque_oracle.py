"""The LorentzTorque unit's outputs computed by the physics pipeline without the FMU, to check
the FMU's plumbing (variables, time, feedthrough) against; the pipeline's pieces are checked
against independent oracles in test_physics.py."""

from dataclasses import asdict

from lorentz_fmu.physics.reference import TorqueParameters
from lorentz_fmu.physics.torque_unit import ATTITUDE_OUTPUTS, OUTPUTS, TorqueUnitModel

DEFAULTS = asdict(TorqueParameters())
INPUTS = ["q1", "q2", "q3", "q4", "wx", "wy", "wz"]
assert set(ATTITUDE_OUTPUTS) <= set(OUTPUTS)


def expected_outputs(params: dict, t: float, q, w) -> dict[str, float]:
    model = TorqueUnitModel(TorqueParameters(**{**DEFAULTS, **params}))
    return {k: float(v) for k, v in model.outputs(t, tuple(map(float, q)), tuple(map(float, w))).items()}


GROUPS = {  # outputs compared relative to the largest magnitude in their group
    "torque": ["Mx", "My", "Mz", "MX", "MY", "MZ"],
    "field": ["BX", "BY", "BZ", "Bx", "By", "Bz", "B"],
    "position": ["X", "Y", "Z", "r"],
    "velocity": ["VX", "VY", "VZ"],
    "anomaly": ["f"],
    "per coulomb": ["MqX", "MqY", "MqZ", "Mqx", "Mqy", "Mqz"],
}


def max_group_error(actual: dict[str, float], expected: dict[str, float]) -> float:
    """1: the largest difference in each output group relative to the group's scale."""
    worst = 0.0
    for names in GROUPS.values():
        scale = max(abs(expected[n]) for n in names) or 1.0
        worst = max(worst, max(abs(actual[n] - expected[n]) for n in names) / scale)
    return worst
