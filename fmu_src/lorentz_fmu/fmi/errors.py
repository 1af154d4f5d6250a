"""Report an error from a pythonfmu slave without crashing the importer.

pythonfmu 0.7.0 turns a Python exception into fmi2Fatal, which is the only way a slave
can make fmi2ExitInitializationMode return a non-OK status. On that path its C++ side
releases the Python instance, its class and its log queue once (``cleanPyObject``) and
again when the importer frees the instance (the destructor), so an importer that frees
the instance, as the standard requires, crashes a few instances later. :func:`fail`
takes the one reference of each that pythonfmu will release twice, logs the message
(pythonfmu forwards it before the fatal status) and raises. Standard library only.
"""

import ctypes

from pythonfmu import Fmi2Slave
from pythonfmu.enums import Fmi2Status


class FmuInputError(ValueError):
    """Invalid parameters or inputs; the message names each one, its value and range."""


def fail(slave, messages: list[str]) -> None:
    """Log each message with status error through the FMI logger, then raise
    :class:`FmuInputError` so that pythonfmu returns fmi2Fatal to the importer."""
    for msg in messages:
        slave.log(msg, Fmi2Status.error)
    for obj in (slave, type(slave), slave.log_queue):
        ctypes.pythonapi.Py_IncRef(ctypes.py_object(obj))
    raise FmuInputError("; ".join(messages))


class SafeSlave(Fmi2Slave):
    """A slave whose doStep never raises: pythonfmu would report fmi2Fatal, ending the
    importer's simulation. An unexpected error discards the step, with its reason logged;
    subclasses implement ``_do_step`` and leave their state as it was when it fails."""

    def do_step(self, current_time, step_size):
        try:
            return self._do_step(current_time, step_size)
        except Exception as exc:
            self.log(
                f"doStep at t = {current_time!r} s discarded: internal error {exc!r}", Fmi2Status.discard
            )
            return False

    def _do_step(self, current_time: float, step_size: float) -> bool:
        raise NotImplementedError
