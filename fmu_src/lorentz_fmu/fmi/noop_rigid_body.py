"""NoopRigidBodyAttitude: RigidBodyAttitude's interface, doing nothing (benchmark floor)."""

from . import rigid_body_attitude as real
from .noop import NoopSlave

VARIABLES = real.VARIABLES
DESCRIPTION = "No-op unit with RigidBodyAttitude's interface (benchmark floor)."
DEFAULT_EXPERIMENT = real.DEFAULT_EXPERIMENT


class NoopRigidBodyAttitude(NoopSlave):
    VARIABLES = real.VARIABLES
