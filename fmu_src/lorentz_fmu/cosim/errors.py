"""How a run ends early: a failing instance (:class:`CoSimulationError`) or a signal
(:class:`InterruptedRunError`, through a :class:`SignalLatch`). Both carry the rows so far."""

from __future__ import annotations

import signal
import threading
from collections.abc import Sequence
from types import FrameType

import numpy as np

from .instance import STATUS, FmuInstance


class CoSimulationError(RuntimeError):
    """An instance failed. ``result`` holds the rows recorded before the failure."""

    def __init__(self, message: str, result: np.ndarray):
        super().__init__(message)
        self.result = result


class InterruptedRunError(CoSimulationError):
    """A signal ended the run at a step boundary; ``signum`` is the signal, ``result`` the rows so far."""

    def __init__(self, message: str, result: np.ndarray, signum: int):
        super().__init__(message, result)
        self.signum = signum


class SignalLatch:
    """While entered, the given signals only record themselves in ``signum`` (the first one
    wins); the master looks at it between steps.

    A Python signal handler runs in the main thread between bytecodes, which during a run is
    mostly inside an instance's own Python code (pythonfmu runs it in this interpreter): the
    default SIGINT handler's KeyboardInterrupt there becomes fmi2Fatal and leaves the
    instance half-released. Installing handlers needs the main thread; elsewhere this does
    nothing.
    """

    def __init__(self, signals: Sequence[int] = (signal.SIGINT, signal.SIGTERM)):
        self.signals = tuple(signals)
        self.signum = 0
        self._previous: dict[int, object] = {}

    def _record(self, signum: int, frame: FrameType | None) -> None:
        if not self.signum:
            self.signum = signum

    def __enter__(self) -> SignalLatch:
        if threading.current_thread() is threading.main_thread():
            for s in self.signals:
                if signal.getsignal(s) is not signal.SIG_IGN:  # ignored by whoever started us: stays so
                    self._previous[s] = signal.signal(s, self._record)
        return self

    def __exit__(self, *exc: object) -> None:
        for s, handler in self._previous.items():
            # None: the previous handler was not installed from Python; the default is closest
            signal.signal(s, signal.SIG_DFL if handler is None else handler)  # type: ignore[arg-type]
        self._previous.clear()


class NoLatch:
    """The latch of a run without one: never set."""

    signum = 0


class InstanceCallError(Exception):
    """A non-OK status from one instance's FMI call, on its way to a CoSimulationError."""

    def __init__(self, instance: FmuInstance, function: str, status: int):
        super().__init__(function)
        self.instance, self.function, self.status = instance, function, status
        instance.worst_status = max(instance.worst_status, status)


def status_name(status: int) -> str:
    return STATUS[status] if 0 <= status < len(STATUS) else f"status {status}"


def reason(instance: FmuInstance) -> str:
    """What the instance logged with status Discard or Error (its own words), else Fatal."""
    own = [m.message for m in instance.messages if m.status in (2, 3)]
    fatal = [m.message for m in instance.messages if m.status == 4]
    return "; ".join(own) if own else fatal[-1] if fatal else "no message logged"


def interrupted(signum: int, t: float, rows: np.ndarray) -> InterruptedRunError:
    try:
        name = signal.Signals(signum).name
    except ValueError:
        name = f"signal {signum}"
    return InterruptedRunError(f"stopped by {name} at t = {t!r} s", rows, signum)
