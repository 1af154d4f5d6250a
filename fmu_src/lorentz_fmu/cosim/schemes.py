"""Coupling schemes: how an exchanged input x with a companion rate input ``d<x>dt`` varies
over a communication step. One strategy object per scheme; :func:`make_scheme` builds one
by name, and ``"auto"`` chooses the best the instances allow.

- :class:`Hold`: zero-order hold (the rate inputs keep their start value, 0).
- :class:`Extrapolate`: the rate of the last step, (x(t) - x(t - step)) / step.
- :class:`PredictorCorrector`: a step with extrapolated rates predicts x(t + step); every
  instance is rolled back with fmi2SetFMUstate and steps again with the rate
  (x(t + step) - x(t)) / step. For the reference spinner it is second order, ten to twenty
  times more accurate than the hold at a tenth of a second, for three times the cost.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

from .connections import Link
from .errors import InstanceCallError
from .instance import FmuInstance, RealBuffer

if TYPE_CHECKING:
    from .master import Master

SCHEMES = ("hold", "extrapolate", "predictor-corrector")  # and "auto": the best the instances allow


class Ramp:
    """The inputs of one instance that have a rate input d<name>dt, and their rates."""

    def __init__(self, instance: FmuInstance, names: list[str]):
        self.instance = instance
        self.inputs = instance.real_buffer(names)
        self.rates = instance.real_buffer([f"d{v}dt" for v in names])
        self.previous: list[float] | None = None  # the values at the last step's start
        self.predicted = [0.0] * len(names)
        self.step_previous = 0.0

    def _read_inputs(self) -> list[float]:
        _check(self.inputs, "fmi2GetReal", self.inputs.read())
        return self.inputs.values[:]

    def set_rates(self, step: float, corrector: bool) -> None:
        """Set the rate inputs for a step of ``step`` [s] from now: extrapolated from the last
        step (zero on the first), or towards the prediction (``corrector``)."""
        now = self._read_inputs()
        if corrector:
            rate = [(p - x) / step for p, x in zip(self.predicted, now, strict=True)]
        elif self.previous is None:
            rate = [0.0] * len(now)
        else:
            rate = [(x - p) / self.step_previous for x, p in zip(now, self.previous, strict=True)]
        if not corrector:
            self.previous, self.step_previous = now, step
        self.rates.values[:] = rate
        _check(self.rates, "fmi2SetReal", self.rates.write())

    def read_prediction(self) -> None:
        """Keep the inputs now (set from the predictor's outputs) as the prediction."""
        self.predicted = self._read_inputs()


def _check(buffer: RealBuffer, function: str, status: int) -> None:
    if status > 1:  # worse than fmi2Warning
        raise InstanceCallError(buffer.instance, function, status)


class Hold:
    """Zero-order hold: one pass per step, the rate inputs untouched."""

    name = "hold"
    ramps: tuple[Ramp, ...] = ()

    def advance(self, master: Master, t: float, step: float) -> None:
        master.step(t, step)


class Extrapolate:
    """One pass per step with the rates of the last step."""

    name = "extrapolate"

    def __init__(self, ramps: Sequence[Ramp]):
        self.ramps = tuple(ramps)

    def advance(self, master: Master, t: float, step: float) -> None:
        master.step(t, step)


class PredictorCorrector(Extrapolate):
    """Predict with extrapolated rates, roll every instance back, correct towards the prediction."""

    name = "predictor-corrector"

    def advance(self, master: Master, t: float, step: float) -> None:
        states = master.save_states()
        master.step(t, step)  # predictor, with extrapolated rates
        master.predict(self.ramps)  # the inputs the instances would see at t + step
        master.restore_states(states)
        master.step(t, step, corrector=True)


Scheme = Hold | Extrapolate  # PredictorCorrector is an Extrapolate


def rate_inputs(instances: Mapping[str, FmuInstance], links: Sequence[Link]) -> dict[str, list[str]]:
    """instance -> its connected inputs that have a companion rate input d<name>dt."""
    per_instance: dict[str, list[str]] = {}
    for link in links:
        if f"d{link.input}dt" in instances[link.target].variables:
            per_instance.setdefault(link.target, []).append(link.input)
    return per_instance


def make_scheme(name: str, instances: Mapping[str, FmuInstance], links: Sequence[Link]) -> Scheme:
    """The scheme ``name`` (or for "auto": the predictor-corrector where some connected input
    has a rate input and every instance can roll back, else the hold), with its ramps."""
    if name not in (*SCHEMES, "auto"):
        raise ValueError(f"scheme = {name!r} is not one of {(*SCHEMES, 'auto')}")
    per_instance = rate_inputs(instances, links)
    if name == "auto":
        can_roll_back = all(i.can_roll_back for i in instances.values())
        name = "predictor-corrector" if per_instance and can_roll_back else "hold"
    if name == "hold":
        return Hold()
    if not per_instance:
        raise ValueError("no connected input has a rate input d<name>dt: use scheme = 'hold'")
    ramps = [Ramp(instances[i], names) for i, names in per_instance.items()]
    return PredictorCorrector(ramps) if name == "predictor-corrector" else Extrapolate(ramps)
