"""A bare FMI 2.0 caller for probes: every call returns its fmi2Status, nothing raises.

Used by the robustness tests inside child processes (a bad call must not be able to take
the test runner down with it); fmpy supplies the library loading and the argument types.
"""

from __future__ import annotations

import ctypes
from ctypes import byref, c_char, c_double, c_int, c_size_t, c_uint, c_void_p

from fmpy import extract, read_model_description
from fmpy.fmi1 import calloc, free
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)

OK, WARNING, DISCARD, ERROR, FATAL = range(5)


class RawUnit:
    """One instance, called through the raw FMI functions."""

    def __init__(self, path: str, name: str = "probe", unzip_dir: str | None = None):
        self.md = read_model_description(path)
        self.dir = unzip_dir or extract(path)
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.messages: list[tuple[int, str]] = []
        self._cb = fmi2CallbackFunctions()
        self._cb.logger = fmi2CallbackLoggerTYPE(self._log)
        self._cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        self._cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        self.slave = FMU2Slave(
            guid=self.md.guid,
            unzipDirectory=self.dir,
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=name,
        )
        self.slave.instantiate(callbacks=self._cb, loggingOn=True)
        self.c = self.slave.component

    def _log(self, component, instance, status, category, message) -> None:
        self.messages.append((int(status), message.decode(errors="replace")))

    def call(self, name: str, *args) -> int:
        return int(getattr(self.slave.dll, name)(self.c, *args))

    def setup(self, start: float = 0.0) -> int:
        return self.call("fmi2SetupExperiment", 0, c_double(0.0), c_double(start), 0, c_double(0.0))

    def initialize(self, start: float = 0.0, values: dict[str, float] | None = None) -> list[int]:
        st = [self.setup(start)]
        for k, v in (values or {}).items():
            st.append(self.set_real([self.vr[k]], [v]))
        st += [self.call("fmi2EnterInitializationMode"), self.call("fmi2ExitInitializationMode")]
        return st

    def get_real(self, vrs: list[int]) -> tuple[int, list[float]]:
        buf = (c_double * len(vrs))()
        return self.call("fmi2GetReal", (c_uint * len(vrs))(*vrs), c_size_t(len(vrs)), buf), list(buf)

    def set_real(self, vrs: list[int], values: list[float]) -> int:
        n = len(vrs)
        return self.call("fmi2SetReal", (c_uint * n)(*vrs), c_size_t(n), (c_double * n)(*values))

    def get_integer(self, vrs: list[int]) -> tuple[int, list[int]]:
        buf = (c_int * len(vrs))()
        return self.call("fmi2GetInteger", (c_uint * len(vrs))(*vrs), c_size_t(len(vrs)), buf), list(buf)

    def set_integer(self, vrs: list[int], values: list[int]) -> int:
        n = len(vrs)
        return self.call("fmi2SetInteger", (c_uint * n)(*vrs), c_size_t(n), (c_int * n)(*values))

    def get(self, names: list[str]) -> list[float]:
        status, values = self.get_real([self.vr[n] for n in names])
        assert status == OK, (status, self.messages[-3:])
        return values

    def do_step(self, t: float, h: float) -> int:
        return self.call("fmi2DoStep", c_double(t), c_double(h), 1)

    def get_state(self, state: c_void_p | None = None) -> tuple[int, c_void_p]:
        state = state if state is not None else c_void_p()
        return self.call("fmi2GetFMUstate", byref(state)), state

    def set_state(self, state: c_void_p) -> int:
        return self.call("fmi2SetFMUstate", state)

    def free_state(self, state: c_void_p) -> int:
        return self.call("fmi2FreeFMUstate", byref(state))

    def serialize(self, state: c_void_p) -> tuple[int, bytes]:
        size = c_size_t()
        st = self.call("fmi2SerializedFMUstateSize", state, byref(size))
        if st != OK:
            return st, b""
        buf = (c_char * size.value)()
        return self.call("fmi2SerializeFMUstate", state, buf, size), bytes(buf)

    def deserialize(self, data: bytes) -> tuple[int, c_void_p]:
        state = c_void_p()
        buf = (c_char * len(data)).from_buffer_copy(data)
        return self.call("fmi2DeSerializeFMUstate", buf, c_size_t(len(data)), byref(state)), state

    def free(self) -> None:
        self.slave.freeInstance()

    def last(self, status: int | None = None) -> str:
        """The last message (of ``status``, if given)."""
        msgs = [m for s, m in self.messages if status is None or s == status]
        return msgs[-1] if msgs else ""


__all__ = ["DISCARD", "ERROR", "FATAL", "OK", "WARNING", "RawUnit", "ctypes"]
