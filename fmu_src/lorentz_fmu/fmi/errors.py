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
