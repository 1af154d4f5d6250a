"""NoopLorentzTorque: LorentzTorque's interface, doing nothing (benchmark floor)."""

from . import lorentz_torque as real
from .noop import NoopSlave

VARIABLES = real.VARIABLES
DESCRIPTION = "No-op unit with LorentzTorque's interface (benchmark floor)."
DEFAULT_EXPERIMENT = real.DEFAULT_EXPERIMENT


class NoopLorentzTorque(NoopSlave):
    VARIABLES = real.VARIABLES
