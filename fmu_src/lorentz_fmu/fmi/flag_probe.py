"""FlagProbe: a small unit with Boolean variables, for the tests of Boolean support (not built by
`lorentz-fmu build`): y = gain * u, negated when ``invert`` differs from the input ``flip``,
and 0 unless ``enabled``. Its outputs follow from its variables alone, so a test can check
every Boolean against an independent expectation.
"""

from .guard import GuardedSlave, finite_number, vars_errors
from .variables import Var, flag, inp, out, param, register

_Y_INIT = ("gain", "invert", "enabled", "u", "flip")
# Registration order fixes the value references: append only.
VARIABLES: list[Var] = [
    param("gain", "1", 2.0, "Gain of y = gain u"),
    flag("invert", False, "If true (and flip false), y = -gain u"),
    flag("enabled", True, "If false, y = 0"),
    inp("u", "1", 1.0, "Input of y = gain u"),
    flag("flip", False, "A Boolean input: toggles the sign of y like invert", causality="input"),
    out("y", "1", "gain u; negated if invert != flip; 0 unless enabled", ("u", "flip"), _Y_INIT),
    Var(
        "sign_negative",
        "output",
        "",
        "invert != flip (y's sign is flipped)",
        type="Boolean",
        depends=("flip",),
        init_depends=("invert", "flip"),
    ),
]
DESCRIPTION = "Test unit with Boolean parameters, a Boolean input and a Boolean output."
DEFAULT_EXPERIMENT = {"startTime": 0.0, "stopTime": 1.0, "stepSize": 0.1}
_NAMES = [v.name for v in VARIABLES if v.causality in ("parameter", "input")]


class FlagProbe(GuardedSlave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        for v in VARIABLES:
            if v.causality in ("parameter", "input"):
                setattr(self, v.name, v.start)
        register(self, VARIABLES, self._getter, self._setter)

    def _getter(self, name: str):
        if name == "y":
            return lambda: (
                self.gain * self.u * (-1.0 if self.invert != self.flip else 1.0) if self.enabled else 0.0
            )
        if name == "sign_negative":
            return lambda: self.invert != self.flip
        return lambda: getattr(self, name)

    def _setter(self, name: str):
        return lambda value: setattr(self, name, value)

    def _exit_initialization(self) -> None:
        if not finite_number(self.gain):
            self.refuse("fmi2ExitInitializationMode", [f"parameter gain = {self.gain!r} is not finite"])

    def _do_step(self, current_time: float, step_size: float) -> bool:
        self._t = current_time + step_size
        return True

    def _state(self) -> dict:
        return {"t": self._t, "vars": {n: getattr(self, n) for n in _NAMES}}

    def _state_errors(self, state: dict) -> list[str]:
        errors = vars_errors(state["vars"], VARIABLES, _NAMES)
        if not finite_number(state["t"]):
            errors.append(f"t = {state['t']!r} s is not a finite time")
        return errors

    def _apply_state(self, state: dict) -> None:
        for n, value in state["vars"].items():
            setattr(self, n, value)
        self._t = float(state["t"])
