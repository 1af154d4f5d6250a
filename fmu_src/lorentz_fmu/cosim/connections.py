"""Connections between instances ("instance.variable" to "instance.variable"), checked
and parsed once against the opened instances; and the one pair this project builds
(:func:`coupling`, its frames and state outputs)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from ..physics.attitude import STATE_NAMES
from .instance import FmuInstance

STATE_OUTPUTS = STATE_NAMES
FRAMES = {"equatorial": ("MX", "MY", "MZ"), "body": ("Mx", "My", "Mz")}
ENVIRONMENT_OUTPUTS = ("MX", "MY", "MZ")  # EnvironmentTorques' sum of its torques, in N
SECOND_PORT = ("MX2", "MY2", "MZ2")  # the attitude unit's second N-frame torque port


@dataclass(frozen=True)
class Connection:
    """An output of one instance feeding an input of another, as "instance.variable"."""

    source: str
    target: str

    @staticmethod
    def split(ref: str) -> tuple[str, str]:
        instance, sep, var = ref.partition(".")
        if not sep or not instance or not var:
            raise ValueError(f"{ref!r} is not of the form instance.variable")
        return instance, var


@dataclass(frozen=True)
class Link:
    """A checked connection, split into its instances and variables."""

    source: str  # instance
    output: str  # its variable
    target: str
    input: str


def coupling(
    frame: str = "equatorial",
    torque: str | None = "torque",
    attitude: str = "attitude",
    environment: str | None = None,
) -> list[Connection]:
    """The connections of the LorentzTorque-RigidBodyAttitude pair, and optionally of an
    EnvironmentTorques instance.

    The attitude's quaternion and body rates feed the torque instance; its torque goes back
    in N components (``frame="equatorial"``, rotated into B inside the attitude unit at every
    integrator stage) or in B components (``frame="body"``, held fixed in B over a step).
    For a spinner the N-frame torque varies far more slowly, so holding it over a
    communication step costs less accuracy (MODEL.md: about five times).

    ``environment`` (an instance name) gets the attitude state too, and its total torque in N
    (MX..MZ) goes to the attitude's second N-frame port MX2..MZ2, whatever ``frame`` is.
    ``torque=None`` leaves the LorentzTorque instance out (the environment alone).
    """
    if frame not in FRAMES:
        raise ValueError(f"frame = {frame!r} is not one of {sorted(FRAMES)}")
    if torque is None and environment is None:
        raise ValueError("coupling() needs a torque or an environment instance (both are None)")
    links: list[Connection] = []
    if torque is not None:
        links += [Connection(f"{attitude}.{v}", f"{torque}.{v}") for v in STATE_OUTPUTS]
        links += [Connection(f"{torque}.{v}", f"{attitude}.{v}") for v in FRAMES[frame]]
    if environment is not None:
        links += [Connection(f"{attitude}.{v}", f"{environment}.{v}") for v in STATE_OUTPUTS]
        links += [
            Connection(f"{environment}.{v}", f"{attitude}.{p}")
            for v, p in zip(ENVIRONMENT_OUTPUTS, SECOND_PORT, strict=True)
        ]
    return links


def resolve(instances: Mapping[str, FmuInstance], connections: Sequence[Connection]) -> list[Link]:
    """The connections as links; ValueError naming the connection for an unknown instance or
    variable, a non-Real variable, a wrong causality or an input connected twice."""
    links: list[Link] = []
    seen_targets: set[str] = set()
    for c in connections:
        si, sv = Connection.split(c.source)
        ti, tv = Connection.split(c.target)
        for name, var, want in ((si, sv, "output"), (ti, tv, "input")):
            if name not in instances:
                raise ValueError(
                    f"connection {c.source} -> {c.target}: unknown unit {name!r} (units: {sorted(instances)})"
                )
            v = instances[name].variable(var)
            if v.type != "Real":
                raise ValueError(
                    f"connection {c.source} -> {c.target}: {name}.{var} is {v.type}; "
                    "only Real connections are supported"
                )
            if v.causality != want:
                raise ValueError(
                    f"connection {c.source} -> {c.target}: {name}.{var} is an {v.causality}, not an {want}"
                )
        if c.target in seen_targets:
            raise ValueError(f"input {c.target} is connected twice")
        seen_targets.add(c.target)
        links.append(Link(si, sv, ti, tv))
    return links
