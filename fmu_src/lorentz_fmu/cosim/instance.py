"""One instance of an FMI 2.0 co-simulation FMU, loaded through fmpy and addressed by
variable name.

A thin layer over ``fmpy.fmi2.FMU2Slave`` that keeps what the instance logs (pythonfmu
forwards log messages only when the importer instantiates with loggingOn, so this always
does), reports doStep's status instead of raising, so a master can act on Discard, and
gives a master everything it needs (initialization, FMU states, raw exchange buffers)
without reaching into fmpy's ``dll``. Host side only: it needs fmpy.
"""

from __future__ import annotations

import ctypes
import shutil
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException, calloc, free
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
    fmi2True,
)
from fmpy.model_description import ScalarVariable

from ..extraction import unzip_dir_for

STATUS = ("OK", "Warning", "Discard", "Error", "Fatal", "Pending")
OK, WARNING, DISCARD, ERROR, FATAL = range(5)


@dataclass(frozen=True)
class LogRecord:
    """One message logged by a unit through the FMI logger."""

    instance: str
    status: int  # fmi2Status
    category: str
    message: str

    def __str__(self) -> str:
        return f"[{STATUS[self.status]}] {self.instance}: {self.message}"


def _boolean(instance: str, name: str, value) -> bool:
    """A Boolean variable's value: True or False (numpy's bool_ too); a number or a string is a
    mistake that bool() would turn into True."""
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    raise TypeError(f"{instance}.{name} is a Boolean variable: {value!r} is not True or False")


class FmuInstance:
    """One instance of an FMI 2.0 CS FMU, addressed by variable name.

    >>> with FmuInstance("build/LorentzTorque.fmu", "torque") as u:  # doctest: +SKIP
    ...     u.set({"Q": 1.0}); u.initialize(0.0)
    ...     u.get(["Mx", "My", "Mz"])
    """

    def __init__(
        self, path: str | Path, instance_name: str = "instance", unzip_dir: str | Path | None = None
    ):
        self.path = Path(path)
        self.instance_name = instance_name
        self.model_description = read_model_description(str(self.path))
        self._owns_dir = unzip_dir is None
        self.unzip_dir = unzip_dir_for(self.path, unzip_dir)  # pythonfmu-safe path, or a clear error
        self.worst_status = OK  # the worst fmi2Status the unit is known to have answered
        self._instantiated = False
        self._terminated = False
        try:
            self._load()
        except BaseException:
            self.close()  # the unzipped copy goes with the failed instance
            raise

    def _load(self) -> None:
        self.variables = {v.name: v for v in self.model_description.modelVariables}
        self.messages: list[LogRecord] = []
        self._callbacks = fmi2CallbackFunctions()
        self._callbacks.logger = fmi2CallbackLoggerTYPE(self._log)
        self._callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        self._callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        # No fmpy.logging.addLoggerProxy here: that proxy keeps one global Python logger, so a
        # second instance would take the first one's messages (and fmpy's own). pythonfmu
        # passes each message as a literal string; another FMU's printf arguments would show
        # unformatted, which loses nothing but the substitution.
        self.slave = FMU2Slave(
            guid=self.model_description.guid,
            unzipDirectory=self.unzip_dir,
            modelIdentifier=self.model_description.coSimulation.modelIdentifier,
            instanceName=self.instance_name,
        )
        self.slave.instantiate(callbacks=self._callbacks, loggingOn=True)
        self._instantiated = True
        # The raw FMI functions (ctypes, argument types set by fmpy), for the hot loop of
        # RealBuffer and do_step_status: they return the fmi2Status instead of raising.
        self.component = self.slave.component
        self.get_real = self.slave.dll.fmi2GetReal
        self.set_real = self.slave.dll.fmi2SetReal
        self.do_step_raw = self.slave.dll.fmi2DoStep

    def _log(self, component, instance_name, status, category, message) -> None:
        self.messages.append(
            LogRecord(
                instance_name.decode(errors="replace") if instance_name else self.instance_name,
                int(status),
                category.decode(errors="replace") if category else "",
                message.decode(errors="replace") if message else "",
            )
        )

    @contextmanager
    def _noting(self) -> Iterator[None]:
        """Keep the status of a failing fmpy call in worst_status (close() acts on it)."""
        try:
            yield
        except FMICallException as exc:
            self.worst_status = max(self.worst_status, exc.status)
            raise

    # --- variables --------------------------------------------------------------------
    def variable(self, name: str) -> ScalarVariable:
        """The fmpy ScalarVariable ``name`` (KeyError naming the instance if there is none)."""
        try:
            return self.variables[name]
        except KeyError:
            raise KeyError(f"{self.instance_name} ({self.path.name}) has no variable {name!r}") from None

    def vr(self, name: str) -> int:
        """The value reference of variable ``name``."""
        return self.variable(name).valueReference

    def set(self, values: dict[str, float | int | bool]) -> None:
        """Set variables by name, grouped by type into one FMI call each."""
        groups: dict[str, tuple[list[int], list]] = {}
        for name, value in values.items():
            var = self.variable(name)
            if var.type == "Boolean":
                value = _boolean(self.instance_name, name, value)
            vrs, vals = groups.setdefault(var.type, ([], []))
            vrs.append(var.valueReference)
            vals.append(value)
        with self._noting():
            self._set_groups(groups)

    def _set_groups(self, groups: dict[str, tuple[list[int], list]]) -> None:
        for vtype, (vrs, vals) in groups.items():
            if vtype == "Real":
                self.slave.setReal(vrs, [float(v) for v in vals])
            elif vtype in ("Integer", "Enumeration"):
                self.slave.setInteger(vrs, [int(v) for v in vals])
            elif vtype == "Boolean":
                self.slave.setBoolean(vrs, vals)
            else:
                raise TypeError(f"{self.instance_name}: cannot set variables of type {vtype}")

    def get(self, names: list[str]) -> list[float | int | bool]:
        """Values of ``names``, in order: Real as float, Integer as int, Boolean as bool."""
        vrs = [self.vr(n) for n in names]
        with self._noting():
            if all(self.variables[n].type == "Real" for n in names):
                return list(self.slave.getReal(vrs))
            getters = {
                "Real": self.slave.getReal,
                "Integer": self.slave.getInteger,
                "Enumeration": self.slave.getInteger,
                "Boolean": self.slave.getBoolean,
            }
            values: list[float | int | bool] = []
            for n, vr in zip(names, vrs, strict=True):
                vtype = self.variables[n].type
                if vtype not in getters:
                    raise TypeError(f"{self.instance_name}: cannot get {n}, a variable of type {vtype}")
                value = getters[vtype]([vr])[0]
                values.append(bool(value) if vtype == "Boolean" else value)
            return values

    # --- life cycle -------------------------------------------------------------------
    def initialize(
        self,
        start_time: float = 0.0,
        stop_time: float | None = None,
        values: dict[str, float | int | bool] | None = None,
    ) -> None:
        """setupExperiment, set ``values``, enter and exit Initialization Mode.

        Raises :class:`fmpy.fmi1.FMICallException` if the unit rejects them; its logged
        reasons are in :attr:`messages`.
        """
        with self._noting():
            self.slave.setupExperiment(startTime=start_time, stopTime=stop_time)
            if values:
                self.set(values)
            self.slave.enterInitializationMode()
            self.slave.exitInitializationMode()

    def do_step(self, t: float, step: float) -> int:
        """fmi2DoStep(t, step); returns the fmi2Status (Discard and Error do not raise)."""
        try:
            self.slave.doStep(t, step, noSetFMUStatePriorToCurrentPoint=fmi2True)
        except FMICallException as exc:
            self.worst_status = max(self.worst_status, exc.status)
            return exc.status
        return OK

    def do_step_status(self, t: float, step: float) -> int:
        """fmi2DoStep(t, step) through the raw function: the fmi2Status, nothing noted (the
        master's hot loop; it records a failure itself)."""
        return self.do_step_raw(self.component, t, step, fmi2True)

    def real_buffer(self, names: Sequence[str], values: ctypes.Array | None = None) -> RealBuffer:
        """A :class:`RealBuffer` for the Real variables ``names`` (sharing ``values`` if given)."""
        return RealBuffer(self, names, values)

    # --- initialization -----------------------------------------------------------------
    def setup_experiment(self, start_time: float, stop_time: float | None = None) -> None:
        with self._noting():
            self.slave.setupExperiment(startTime=start_time, stopTime=stop_time)

    def enter_initialization_mode(self) -> None:
        with self._noting():
            self.slave.enterInitializationMode()

    def exit_initialization_mode(self) -> None:
        with self._noting():
            self.slave.exitInitializationMode()

    # --- FMU states -----------------------------------------------------------------------
    @property
    def can_roll_back(self) -> bool:
        """Whether the FMU declares fmi2GetFMUstate/fmi2SetFMUstate."""
        return bool(self.model_description.coSimulation.canGetAndSetFMUstate)

    # (try/except rather than _noting: these run three times per instance and step in the
    # predictor-corrector)
    def get_state(self) -> object:
        """A new FMU state (an opaque fmi2FMUstate) of the instance now; free it with free_state."""
        try:
            return self.slave.getFMUstate()
        except FMICallException as exc:
            self.worst_status = max(self.worst_status, exc.status)
            raise

    def set_state(self, state: object) -> None:
        try:
            self.slave.setFMUstate(state)
        except FMICallException as exc:
            self.worst_status = max(self.worst_status, exc.status)
            raise

    def free_state(self, state: object) -> None:
        try:
            self.slave.freeFMUstate(state)
        except FMICallException as exc:
            self.worst_status = max(self.worst_status, exc.status)
            raise

    def problems(self) -> list[LogRecord]:
        """Messages logged with status Warning or worse."""
        return [m for m in self.messages if m.status >= WARNING]

    def close(self) -> None:
        """Terminate (if still possible) and free the instance, then remove the unzipped copy.

        After fmi2Error or fmi2Fatal the FMI 2.0 state machine allows no fmi2Terminate: the
        instance is only freed."""
        if self._instantiated:
            try:
                if not self._terminated and self.worst_status < ERROR:
                    self.slave.terminate()
            except (FMICallException, OSError):
                pass
            finally:
                self._terminated = True
            self.slave.freeInstance()
            self._instantiated = False
        elif getattr(self, "slave", None) is not None:  # loaded, but fmi2Instantiate failed
            self.slave.freeLibrary()
            self.slave = None
        if self._owns_dir:
            shutil.rmtree(self.unzip_dir, ignore_errors=True)
            self._owns_dir = False

    def __enter__(self) -> FmuInstance:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class RealBuffer:
    """Values of some Real variables of one instance in one ctypes array, moved by one raw
    fmi2GetReal or fmi2SetReal: a master's exchange without per-value Python objects.

    ``read`` and ``write`` return the fmi2Status. Two buffers may share ``values``, so that a
    connection's values go from the source's getReal to the target's setReal unchanged."""

    __slots__ = ("_component", "_get", "_set", "instance", "n", "names", "values", "view", "vr")

    def __init__(self, instance: FmuInstance, names: Sequence[str], values: ctypes.Array | None = None):
        n = len(names)
        self.instance, self.names, self.n = instance, tuple(names), n
        self.vr = (ctypes.c_uint * n)(*[instance.vr(v) for v in names])
        self.values = values if values is not None else (ctypes.c_double * n)()
        self.view = np.frombuffer(memoryview(self.values), dtype=np.float64)  # the values, not a copy
        # bound now: a wrapper put on the instance before this buffer exists is honoured
        self._component, self._get, self._set = instance.component, instance.get_real, instance.set_real

    def read(self) -> int:
        """fmi2GetReal of the variables into ``values``."""
        return self._get(self._component, self.vr, self.n, self.values)

    def write(self) -> int:
        """fmi2SetReal of the variables from ``values``."""
        return self._set(self._component, self.vr, self.n, self.values)
