"""No-op slaves with the real units' interfaces: the floor of this architecture's cost
(pythonfmu call overhead), for benchmarks. Not built by `lorentz-fmu build`."""

from typing import ClassVar

from pythonfmu import Fmi2Slave

from .variables import Var, register


class NoopSlave(Fmi2Slave):
    """Registers ``VARIABLES`` like the real unit; doStep does nothing, outputs hold 0."""

    VARIABLES: ClassVar[list[Var]] = []

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._values = {v.name: (v.start if v.start is not None else 0) for v in self.VARIABLES}
        register(self, self.VARIABLES, self._getter, self._setter)

    def _getter(self, name):
        return lambda: self._values[name]

    def _setter(self, name):
        return lambda value: self._values.__setitem__(name, value)

    def do_step(self, current_time, step_size):
        return True
