"""The native engine: the fixed-step loop of :class:`lorentz_fmu.cosim.Master` in C
(``native/master.c``), for units whose every call is native code.

Python opens and initializes the instances exactly as :class:`Master` does (the same
fmpy instances, the same initial exchange); then ``lfm_run`` takes their FMI functions,
components, connection groups, rate ramps and recorders and steps to the stop time with
the same calls in the same order and the same arithmetic as :meth:`Master.run` and the
schemes, so that the result is bit-identical to the Python engine's. The per-step Python
work (about 40 us a coupled step) goes; what stays is the units' own cost.

Differences that do not touch the result: the predictor-corrector reuses each instance's
FMU state from step to step (fmi2GetFMUstate into the previous pointer) instead of
allocating and freeing one per step; SIGINT/SIGTERM are caught by a C handler while the
loop runs (a Python handler cannot run inside a C call) and land in the latch.

The engine library is compiled on first use (``native_build.build_engine``) into
``build/native/``; without a C compiler :func:`engine_available` is False.
"""

from __future__ import annotations

import ctypes
import xml.etree.ElementTree as ET
import zipfile
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..connections import Connection
from ..errors import (
    InstanceCallError,
    SignalLatch,
    interrupted,
)
from ..instance import ERROR
from ..master import Master, simulate
from ..schemes import Extrapolate, Hold, PredictorCorrector

ENGINES = ("python", "native", "auto")
FUNCTIONS = (
    "fmi2GetReal",
    "fmi2SetReal",
    "fmi2DoStep",
    "fmi2GetFMUstate",
    "fmi2SetFMUstate",
    "fmi2FreeFMUstate",
)
DONE, FAILED, INTERRUPTED = range(3)
_P = ctypes.c_void_p
_UINTS = ctypes.POINTER(ctypes.c_uint)
_DOUBLES = ctypes.POINTER(ctypes.c_double)
PROGRESS = ctypes.CFUNCTYPE(None, ctypes.c_longlong, ctypes.c_longlong)


class _Unit(ctypes.Structure):
    _fields_ = [
        ("component", _P),
        ("get_real", _P),
        ("set_real", _P),
        ("do_step", _P),
        ("get_state", _P),
        ("set_state", _P),
        ("free_state", _P),
    ]


class _Group(ctypes.Structure):
    _fields_ = [
        ("source", ctypes.c_int),
        ("target", ctypes.c_int),
        ("n", ctypes.c_size_t),
        ("vr_out", _UINTS),
        ("vr_in", _UINTS),
        ("values", _DOUBLES),
    ]


class _Ramp(ctypes.Structure):
    _fields_ = [
        ("unit", ctypes.c_int),
        ("n", ctypes.c_size_t),
        ("vr_in", _UINTS),
        ("vr_rate", _UINTS),
        ("work", _DOUBLES),
    ]


class _Recorder(ctypes.Structure):
    _fields_ = [
        ("unit", ctypes.c_int),
        ("n", ctypes.c_size_t),
        ("vr", _UINTS),
        ("columns", ctypes.POINTER(ctypes.c_longlong)),
        ("values", _DOUBLES),
    ]


class _Run(ctypes.Structure):
    _fields_ = [
        ("n_units", ctypes.c_int),
        ("n_groups", ctypes.c_int),
        ("n_ramps", ctypes.c_int),
        ("n_recorders", ctypes.c_int),
        ("units", ctypes.POINTER(_Unit)),
        ("groups", ctypes.POINTER(_Group)),
        ("ramps", ctypes.POINTER(_Ramp)),
        ("recorders", ctypes.POINTER(_Recorder)),
        ("states", ctypes.POINTER(_P)),
        ("scheme", ctypes.c_int),
        ("gauss_seidel", ctypes.c_int),
        ("start", ctypes.c_double),
        ("stop", ctypes.c_double),
        ("step", ctypes.c_double),
        ("n_steps", ctypes.c_longlong),
        ("data", _DOUBLES),
        ("n_cols", ctypes.c_longlong),
        ("rows", ctypes.c_longlong),
        ("interrupt", ctypes.POINTER(ctypes.c_int)),
        ("progress", PROGRESS),
        ("fail_unit", ctypes.c_int),
        ("fail_function", ctypes.c_int),
        ("fail_status", ctypes.c_int),
        ("time", ctypes.c_double),
        ("output_every", ctypes.c_longlong),
    ]


_library: ctypes.CDLL | None = None


def engine_library() -> ctypes.CDLL:
    """The engine's shared library, compiled first if missing or stale (NativeBuildError
    without a C compiler)."""
    global _library
    if _library is None:
        from ...native_build import build_engine

        lib = ctypes.CDLL(str(build_engine()))
        lib.lfm_run.argtypes = [ctypes.POINTER(_Run)]
        lib.lfm_run.restype = ctypes.c_int
        lib.lfm_catch_signals.argtypes = [ctypes.POINTER(ctypes.c_int), ctypes.c_int, ctypes.c_int]
        lib.lfm_catch_signals.restype = ctypes.c_int
        lib.lfm_release_signals.argtypes = []
        lib.lfm_release_signals.restype = None
        _library = lib
    return _library


def engine_available() -> bool:
    """Whether the engine library is built or can be (a C compiler is found)."""
    from ...native_build import NativeBuildError

    try:
        engine_library()
    except NativeBuildError:
        return False
    return True


def is_native_fmu(path: str | Path) -> bool:
    """Whether the FMU runs without an execution tool (needsExecutionTool is not "true"):
    its calls are native code, which the engine may call without Python."""
    try:
        with zipfile.ZipFile(path) as z:
            root = ET.fromstring(z.read("modelDescription.xml"))
    except (OSError, KeyError, zipfile.BadZipFile, ET.ParseError):
        return False
    cs = root.find("CoSimulation")
    return cs is not None and cs.get("needsExecutionTool", "false") != "true"


def choose_engine(engine: str, units: Mapping[str, str | Path]) -> str:
    """ "python" or "native" for ``engine`` (one of ENGINES); "auto" is native when every unit
    is a native FMU and the engine library is built or can be."""
    if engine not in ENGINES:
        raise ValueError(f"engine = {engine!r} is not one of {ENGINES}")
    if engine == "auto":
        native = all(is_native_fmu(p) for p in units.values()) and engine_available()
        return "native" if native else "python"
    if engine == "native":
        for name, path in units.items():
            if not is_native_fmu(path):
                raise ValueError(
                    f"engine = 'native' needs native FMUs (needsExecutionTool not true): unit {name} "
                    f"({Path(path).name}) needs an execution tool; use engine = 'python'"
                )
    return engine


def _address(dll: ctypes.CDLL, name: str) -> int | None:
    try:
        return ctypes.cast(getattr(dll, name), _P).value
    except AttributeError:  # not exported (an FMU that cannot roll back)
        return None


class NativeMaster(Master):
    """:class:`Master` with the stepping loop in C (``lfm_run``)."""

    def _plan_run(self) -> _Run:
        index = {id(i): k for k, i in enumerate(self.order)}
        units = (_Unit * len(self.order))()
        for k, i in enumerate(self.order):
            dll = i.slave.dll
            units[k] = _Unit(
                i.component,
                *(
                    _address(dll, f)
                    for f in (
                        "fmi2GetReal",
                        "fmi2SetReal",
                        "fmi2DoStep",
                        "fmi2GetFMUstate",
                        "fmi2SetFMUstate",
                        "fmi2FreeFMUstate",
                    )
                ),
            )
        groups = (_Group * max(1, len(self.groups)))()
        for k, g in enumerate(self.groups):
            groups[k] = _Group(
                index[id(g.source)],
                index[id(g.target)],
                g.outputs.n,
                g.outputs.vr,
                g.inputs.vr,
                g.outputs.values,
            )
        ramps = (_Ramp * max(1, len(self.scheme.ramps)))()
        self._work: list[ctypes.Array] = []  # kept alive for the run
        for k, r in enumerate(self.scheme.ramps):
            work = (ctypes.c_double * (4 * r.inputs.n))()
            self._work.append(work)
            ramps[k] = _Ramp(index[id(r.instance)], r.inputs.n, r.inputs.vr, r.rates.vr, work)
        recorders = (_Recorder * max(1, len(self.recorders)))()
        for k, rec in enumerate(self.recorders):
            cols = (ctypes.c_longlong * len(rec.columns))(*[int(c) for c in rec.columns])
            self._work.append(cols)
            recorders[k] = _Recorder(
                index[id(rec.instance)], rec.outputs.n, rec.outputs.vr, cols, rec.outputs.values
            )
        scheme = self.scheme
        code = 2 if isinstance(scheme, PredictorCorrector) else 1 if isinstance(scheme, Extrapolate) else 0
        assert code or isinstance(scheme, Hold)
        if code == 2:
            for k, i in enumerate(self.order):
                if not (units[k].get_state and units[k].set_state and units[k].free_state):
                    raise ValueError(f"{i.instance_name} ({i.path.name}) exports no FMU state functions")
        self._states = (_P * len(self.order))()
        self._flag = ctypes.c_int(0)
        self._progress_error: BaseException | None = None
        self._progress = PROGRESS(self._report) if self.progress else PROGRESS()
        data = self._data
        assert data.flags.c_contiguous and data.dtype == np.float64
        self._plan_parts = (units, groups, ramps, recorders)
        return _Run(
            len(self.order),
            len(self.groups),
            len(self.scheme.ramps),
            len(self.recorders),
            units,
            groups,
            ramps,
            recorders,
            self._states,
            code,
            int(self._gauss_seidel),
            self.start,
            self.stop,
            self.step_size,
            self.n_steps,
            data.ctypes.data_as(_DOUBLES),
            data.shape[1],
            self.rows,
            ctypes.pointer(self._flag),
            self._progress,
            -1,
            0,
            0,
            self.start,
            self.output_every,
        )

    def _report(self, k: int, n: int) -> None:
        # ctypes would print and swallow an exception raised in a callback: keep it, stop the
        # loop at this step (through the interrupt flag) and raise it after the C call
        try:
            if self.progress is not None:
                self.progress(int(k), int(n))
        except BaseException as exc:
            self._progress_error = exc
            self._flag.value = -1

    def _loop(self, lib: ctypes.CDLL) -> None:
        run = self._plan_run()
        latch = self.latch
        previous = latch._previous if isinstance(latch, SignalLatch) else {}
        catching = bool(previous)
        if catching:
            import signal

            lib.lfm_catch_signals(
                ctypes.byref(self._flag),
                int(signal.SIGINT in previous),
                int(signal.SIGTERM in previous),
            )
        try:
            outcome = lib.lfm_run(ctypes.byref(run))
        finally:
            if catching:
                lib.lfm_release_signals()
        self.rows, self.time = int(run.rows), float(run.time)
        if self._progress_error is not None:
            raise self._progress_error
        if self._flag.value and not latch.signum:
            latch.signum = self._flag.value
        if outcome == FAILED:
            if run.fail_unit < 0:
                raise RuntimeError("the native engine takes at most 64 instances with rate inputs")
            raise InstanceCallError(self.order[run.fail_unit], FUNCTIONS[run.fail_function], run.fail_status)
        if outcome == INTERRUPTED:
            raise interrupted(latch.signum, float(self._data[self.rows - 1, 0]), self.result())

    def _free_states(self) -> None:
        states = getattr(self, "_states", None)
        if states is None:
            return
        for k, i in enumerate(self.order):
            if states[k] and i.worst_status < ERROR:  # after Error/Fatal only fmi2FreeInstance
                state = _P(states[k])
                i.slave.dll.fmi2FreeFMUstate(i.component, ctypes.byref(state))
            states[k] = None

    def run(self) -> np.ndarray:
        """As :meth:`Master.run`, the steps taken by the C loop."""
        self._lib = engine_library()  # before any FMU is loaded
        return super().run()

    def step_to_stop(self) -> None:
        try:
            self._loop(self._lib)
        finally:
            self._free_states()


def simulate_native(
    units: Mapping[str, str | Path], connections: Sequence[Connection], **kwargs: Any
) -> np.ndarray:
    """The result array of :func:`lorentz_fmu.cosim.simulate` (same arguments, same bits),
    stepped by the C engine."""
    return simulate(units, connections, master_class=NativeMaster, **kwargs)


__all__ = ["ENGINES", "NativeMaster", "choose_engine", "engine_available", "is_native_fmu", "simulate_native"]
