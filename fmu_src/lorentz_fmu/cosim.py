"""A fixed-step co-simulation master for FMI 2.0 CS units, on fmpy's FMU2Slave.

    units = {"attitude": "build/RigidBodyAttitude.fmu", "torque": "build/LorentzTorque.fmu"}
    result = simulate(units, coupling("equatorial"), stop=300.0, step=0.1,
                      parameters={"torque": {"Q": 1.0}}, outputs=["attitude.wz", "torque.MX"])

- Initialization: every unit enters Initialization Mode, then the connections are
  propagated (as often as there are units, which settles any acyclic chain of direct
  feedthrough) so that every input sees its source's initial output before the first
  step. Unlike fmpy's ``simulate_ssp``, no input starts at zero.
- Stepping: Gauss-Seidel in the order of ``units`` (default: each unit takes its inputs from
  the newest outputs, then steps) or Jacobi (all inputs from the outputs at t).
- Coupling scheme (``scheme``): over a step, an input with a companion rate input
  ``d<name>dt`` is held ("hold"), extrapolated from the last step ("extrapolate"), or
  interpolated between its value at t and a predicted value at t + h ("predictor-corrector",
  which rolls every unit back with fmi2SetFMUstate and steps again). The default, "auto",
  takes the predictor-corrector wherever the units allow it: for the reference spinner it is
  second order, and ten to twenty times more accurate than the hold at a tenth of a second,
  for three times the cost of a step.
- Results: a structured numpy array, ``time`` first, then ``instance.variable`` columns,
  which ``fmpy.util.write_csv`` and ``fmpy.util.plot_result`` accept.
- Failure: a unit's Discard, Error or Fatal from any call (instantiation, initialization,
  get, set, doStep, state save and restore) stops the run with :class:`CoSimulationError`,
  naming the unit (instance and FMU), the time and the unit's logged reason; it carries the
  rows so far. Every unit is freed, whatever happens; one that answered Error or Fatal is
  not terminated (the FMI 2.0 state machine allows only fmi2FreeInstance then).
- Interruption: with ``interrupt`` (a :class:`SignalLatch`), a signal ends the run at the next
  step boundary with :class:`InterruptedRunError`, which carries the rows so far.
- Memory: the rows are held in memory; a run that would need more than
  ``MAX_RESULT_BYTES`` is refused before any unit is loaded.

The exchange uses preallocated ctypes arrays: a connection group's values go from the
source's fmi2GetReal to the target's fmi2SetReal through one buffer.
"""

from __future__ import annotations

import ctypes
import math
import signal
import threading
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import fmi2True

from .physics.attitude import STATE_NAMES
from .units import STATUS, FmuUnit

STATE_OUTPUTS = STATE_NAMES
FRAMES = {"equatorial": ("MX", "MY", "MZ"), "body": ("Mx", "My", "Mz")}
ALGORITHMS = ("gauss-seidel", "jacobi")
# How an exchanged value varies over a step, for inputs x with a companion rate input dxdt:
# "hold" (zero-order hold, rates 0), "extrapolate" (the rate of the last step), or
# "predictor-corrector" (a step with extrapolated rates predicts the values at t + h; every
# unit is rolled back with fmi2SetFMUstate and steps again with the rate (x(t+h) - x(t)) / h).
SCHEMES = ("hold", "extrapolate", "predictor-corrector")  # and "auto": the best the units allow
# The result is one in-memory array (the API's contract; fmpy.util's writers and plots take
# it whole), so a run whose rows would not fit is refused up front rather than failing in
# numpy or, worse, swapping. 2 GiB is 3.3e7 rows of the reference scenario's 16 columns.
MAX_RESULT_BYTES = 2 * 1024**3


@dataclass(frozen=True)
class Connection:
    """An output of one unit feeding an input of another, as "instance.variable"."""

    source: str
    target: str

    @staticmethod
    def split(ref: str) -> tuple[str, str]:
        unit, sep, var = ref.partition(".")
        if not sep or not unit or not var:
            raise ValueError(f"{ref!r} is not of the form instance.variable")
        return unit, var


def coupling(
    frame: str = "equatorial", torque: str = "torque", attitude: str = "attitude"
) -> list[Connection]:
    """The connections of the LorentzTorque-RigidBodyAttitude pair.

    The attitude's quaternion and body rates feed the torque unit; its torque goes back in
    N components (``frame="equatorial"``, rotated into B inside the attitude unit at every
    integrator stage) or in B components (``frame="body"``, held fixed in B over a step).
    For a spinner the N-frame torque varies far more slowly, so holding it over a
    communication step costs less accuracy (MODEL.md: about five times).
    """
    if frame not in FRAMES:
        raise ValueError(f"frame = {frame!r} is not one of {sorted(FRAMES)}")
    links = [Connection(f"{attitude}.{v}", f"{torque}.{v}") for v in STATE_OUTPUTS]
    links += [Connection(f"{torque}.{v}", f"{attitude}.{v}") for v in FRAMES[frame]]
    return links


class CoSimulationError(RuntimeError):
    """A unit failed. ``result`` holds the rows recorded before the failure."""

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
    wins); the driver looks at it between steps.

    A Python signal handler runs in the main thread between bytecodes, which during a run is
    mostly inside a unit's own Python code (pythonfmu runs it in this interpreter): the
    default SIGINT handler's KeyboardInterrupt there becomes fmi2Fatal and leaves the unit
    half-released. Installing handlers needs the main thread; elsewhere this does nothing.
    """

    def __init__(self, signals: Sequence[int] = (signal.SIGINT, signal.SIGTERM)):
        self.signals = tuple(signals)
        self.signum = 0
        self._previous: dict[int, object] = {}

    def _record(self, signum: int, frame) -> None:
        if not self.signum:
            self.signum = signum

    def __enter__(self) -> SignalLatch:
        if threading.current_thread() is threading.main_thread():
            for s in self.signals:
                if signal.getsignal(s) is not signal.SIG_IGN:  # ignored by whoever started us: stays so
                    self._previous[s] = signal.signal(s, self._record)
        return self

    def __exit__(self, *exc) -> None:
        for s, handler in self._previous.items():
            # None: the previous handler was not installed from Python; the default is closest
            signal.signal(s, signal.SIG_DFL if handler is None else handler)
        self._previous.clear()


class _NoLatch:
    signum = 0


class _UnitError(Exception):
    """A non-OK status from one unit's FMI call, on its way to a CoSimulationError."""

    def __init__(self, unit: FmuUnit, function: str, status: int):
        super().__init__(function)
        self.unit, self.function, self.status = unit, function, status
        unit.worst_status = max(unit.worst_status, status)


class _Group:
    """The Real connections from one source unit into one target unit."""

    def __init__(self, source: FmuUnit, target: FmuUnit, pairs: list[tuple[str, str]]):
        n = len(pairs)
        self.source, self.target, self.n = source, target, n
        self.src_vr = (ctypes.c_uint * n)(*[source.vr(s) for s, _ in pairs])
        self.dst_vr = (ctypes.c_uint * n)(*[target.vr(t) for _, t in pairs])
        self.buf = (ctypes.c_double * n)()

    def fetch(self) -> None:
        s = self.source
        _check(s, "fmi2GetReal", s.get_real(s.component, self.src_vr, self.n, self.buf))

    def deliver(self) -> None:
        t = self.target
        _check(t, "fmi2SetReal", t.set_real(t.component, self.dst_vr, self.n, self.buf))

    def transfer(self) -> None:
        self.fetch()
        self.deliver()


class _Recorder:
    """Outputs of one unit copied into columns of the result at each sample."""

    def __init__(self, unit: FmuUnit, names: list[str], columns: list[int]):
        n = len(names)
        self.unit, self.n, self.columns = unit, n, np.array(columns)
        self.vr = (ctypes.c_uint * n)(*[unit.vr(v) for v in names])
        self.buf = (ctypes.c_double * n)()
        self.view = np.frombuffer(self.buf, dtype=np.float64)

    def sample(self, row: np.ndarray) -> None:
        u = self.unit
        _check(u, "fmi2GetReal", u.get_real(u.component, self.vr, self.n, self.buf))
        row[self.columns] = self.view


class _Ramp:
    """The inputs of one unit that have a rate input d<name>dt, and their rates."""

    def __init__(self, unit: FmuUnit, names: list[str]):
        n = len(names)
        self.unit, self.n = unit, n
        self.value_vr = (ctypes.c_uint * n)(*[unit.vr(v) for v in names])
        self.rate_vr = (ctypes.c_uint * n)(*[unit.vr(f"d{v}dt") for v in names])
        self.buf = (ctypes.c_double * n)()
        self.rates = (ctypes.c_double * n)()
        self.previous: list[float] | None = None  # the values at the last step's start
        self.predicted = [0.0] * n
        self.h_previous = 0.0

    def set_rates(self, h: float, corrector: bool) -> None:
        u = self.unit
        _check(u, "fmi2GetReal", u.get_real(u.component, self.value_vr, self.n, self.buf))
        now = self.buf[:]
        if corrector:
            rate = [(p - x) / h for p, x in zip(self.predicted, now, strict=True)]
        elif self.previous is None:
            rate = [0.0] * self.n
        else:
            rate = [(x - p) / self.h_previous for x, p in zip(now, self.previous, strict=True)]
        if not corrector:
            self.previous, self.h_previous = now, h
        self.rates[:] = rate
        _check(u, "fmi2SetReal", u.set_real(u.component, self.rate_vr, self.n, self.rates))

    def read_prediction(self) -> None:
        u = self.unit
        _check(u, "fmi2GetReal", u.get_real(u.component, self.value_vr, self.n, self.buf))
        self.predicted = self.buf[:]


def _auto_scheme(opened: Mapping[str, FmuUnit], connections: Sequence[Connection]) -> str:
    """Predictor-corrector where some connected input has a rate input and every unit can
    roll back; the zero-order hold otherwise."""
    has_rates = bool(_rate_inputs(opened, connections))
    can_roll_back = all(u.model_description.coSimulation.canGetAndSetFMUstate for u in opened.values())
    return "predictor-corrector" if has_rates and can_roll_back else "hold"


def _rate_inputs(opened: Mapping[str, FmuUnit], connections: Sequence[Connection]) -> dict[str, list[str]]:
    """unit -> its connected inputs that have a companion rate input d<name>dt."""
    per_unit: dict[str, list[str]] = {}
    for c in connections:
        unit, var = Connection.split(c.target)
        if f"d{var}dt" in opened[unit].variables:
            per_unit.setdefault(unit, []).append(var)
    return per_unit


def _ramps(opened: Mapping[str, FmuUnit], connections: Sequence[Connection]) -> list[_Ramp]:
    per_unit = _rate_inputs(opened, connections)
    if not per_unit:
        raise ValueError("no connected input has a rate input d<name>dt: use scheme = 'hold'")
    return [_Ramp(opened[u], names) for u, names in per_unit.items()]


def _check(unit: FmuUnit, function: str, status: int) -> None:
    if status > 1:  # worse than fmi2Warning
        raise _UnitError(unit, function, status)


def _size(n_bytes: float) -> str:
    for unit, scale in (("TiB", 2**40), ("GiB", 2**30), ("MiB", 2**20)):
        if n_bytes >= scale:
            return f"{n_bytes / scale:.3g} {unit}"
    return f"{n_bytes:.0f} B"


def result_rows(start: float, stop: float, step: float) -> float:
    """[1] The rows a run records: its initial row and one per communication step (inf if
    the count overflows)."""
    n = (stop - start) / step
    return max(1, math.ceil(n - 1e-9)) + 1 if math.isfinite(n) else math.inf


def check_result_size(start: float, stop: float, step: float, n_outputs: int) -> int:
    """[1] The rows a run records; ValueError with the row count and the memory when they
    would take more than ``MAX_RESULT_BYTES``."""
    rows = result_rows(start, stop, step)
    n_bytes = rows * (n_outputs + 1) * 8.0
    if n_bytes > MAX_RESULT_BYTES:
        count = f"{rows} rows" if math.isfinite(rows) else "more rows than a float can count"
        raise ValueError(
            f"stop = {stop!r} s with step = {step!r} s from start = {start!r} s is {count} of "
            f"{n_outputs + 1} columns, {_size(n_bytes)} of memory, more than the "
            f"{_size(MAX_RESULT_BYTES)} a run may record: "
            "take a larger step, an earlier stop or fewer outputs"
        )
    return int(rows)


def _reason(unit: FmuUnit) -> str:
    """What the unit logged with status Discard or Error (its own words), else Fatal."""
    own = [m.message for m in unit.messages if m.status in (2, 3)]
    fatal = [m.message for m in unit.messages if m.status == 4]
    return "; ".join(own) if own else fatal[-1] if fatal else "no message logged"


def simulate(
    units: Mapping[str, str | Path],
    connections: Sequence[Connection],
    stop: float,
    step: float,
    parameters: Mapping[str, Mapping[str, float | int]] | None = None,
    outputs: Sequence[str] | None = None,
    start: float = 0.0,
    algorithm: str = "gauss-seidel",
    progress: Callable[[int, int], None] | None = None,
    scheme: str = "auto",
    interrupt: SignalLatch | None = None,
) -> np.ndarray:
    """Run the units from ``start`` to ``stop`` [s] with communication step ``step`` [s].

    ``units`` maps instance names to FMU files, in Gauss-Seidel order. ``outputs`` lists
    "instance.variable" columns to record (default: every connected source). ``progress``
    is called as progress(k, n) after step k of n. ``interrupt``: once its ``signum`` is
    non-zero, the run ends at the next step boundary with :class:`InterruptedRunError`.
    """
    if algorithm not in ALGORITHMS:
        raise ValueError(f"algorithm = {algorithm!r} is not one of {ALGORITHMS}")
    if scheme not in (*SCHEMES, "auto"):
        raise ValueError(f"scheme = {scheme!r} is not one of {(*SCHEMES, 'auto')}")
    if not (math.isfinite(step) and step > 0.0):
        raise ValueError(f"step = {step!r} s must be positive and finite")
    if not (math.isfinite(start) and math.isfinite(stop) and stop > start):
        raise ValueError(f"stop = {stop!r} s must be finite and after start = {start!r} s")
    if start + step == start:
        raise ValueError(f"step = {step!r} s is below the resolution of the time near start = {start!r} s")
    parameters = parameters or {}
    for name in parameters:
        if name not in units:
            raise ValueError(f"parameters given for unknown unit {name!r} (units: {sorted(units)})")
    outputs = list(outputs) if outputs is not None else list(dict.fromkeys(c.source for c in connections))
    for ref in outputs:
        if outputs.count(ref) > 1:
            raise ValueError(f"output {ref} is listed twice")
    n_steps = check_result_size(start, stop, step, len(outputs)) - 1
    latch = interrupt if interrupt is not None else _NoLatch
    dtype = np.dtype([("time", np.float64)] + [(o, np.float64) for o in outputs])
    data = np.zeros((n_steps + 1, len(outputs) + 1))
    done = 0  # rows recorded

    def result() -> np.ndarray:
        # the rows as records, without a second copy of a complete run
        rows = data[:done].view(dtype)[:, 0]
        return rows if done == len(data) else rows.copy()

    opened: dict[str, FmuUnit] = {}
    t = start
    phase = "initialization"
    current: FmuUnit | None = None  # the unit of the fmpy-level call under way (for its errors)
    try:
        for name, path in units.items():
            try:
                opened[name] = FmuUnit(path, name)
            except Exception as exc:  # whatever fmpy or the unit raises: name the unit
                raise CoSimulationError(
                    f"{name} ({Path(path).name}) could not be instantiated: {exc}", result()
                ) from None
        groups = _groups(opened, connections)
        into = {name: [g for g in groups if g.target is u] for name, u in opened.items()}
        recorders = _recorders(opened, outputs)
        order = list(opened.values())
        try:
            for u in order:
                current = u
                u.slave.setupExperiment(startTime=start, stopTime=stop)
                u.set(dict(parameters.get(u.instance_name, {})))
                u.slave.enterInitializationMode()
            for _ in order:
                for g in groups:
                    g.transfer()
            for u in order:
                current = u
                u.slave.exitInitializationMode()
            current = None
            for g in groups:  # outputs may change when initialization ends
                g.transfer()
            row = data[0]
            row[0] = t
            for r in recorders:
                r.sample(row)
            done = 1
            phase = "step"
            if latch.signum:
                raise _interrupted(latch.signum, t, result())
            gauss_seidel = algorithm == "gauss-seidel"
            if scheme == "auto":
                scheme = _auto_scheme(opened, connections)
            ramps = _ramps(opened, connections) if scheme != "hold" else []
            ramps_of = {name: [r for r in ramps if r.unit is u] for name, u in opened.items()}

            def one_pass(t: float, h: float, corrector: bool = False) -> None:
                if not gauss_seidel:
                    # Jacobi: every output is read before any input is set (with direct
                    # feedthrough, reading after setting would make it Gauss-Seidel).
                    for g in groups:
                        g.fetch()
                    for g in groups:
                        g.deliver()
                for u in order:
                    if gauss_seidel:
                        for g in into[u.instance_name]:
                            g.transfer()
                    for ramp in ramps_of[u.instance_name]:
                        ramp.set_rates(h, corrector)
                    status = u.do_step_raw(u.component, t, h, fmi2True)
                    if status > 1:  # worse than fmi2Warning
                        raise _UnitError(u, "fmi2DoStep", status)

            for k in range(n_steps):
                t = start + k * step
                h = min(step, stop - t) if k == n_steps - 1 else step
                if scheme == "predictor-corrector":
                    states = []
                    for u in order:
                        current = u
                        states.append(u.slave.getFMUstate())
                    current = None
                    one_pass(t, h)  # predictor, with extrapolated rates
                    for ramp in ramps:  # the inputs the units would see at t + h
                        for g in into[ramp.unit.instance_name]:
                            g.transfer()
                        ramp.read_prediction()
                    for u, state in zip(order, states, strict=True):
                        current = u
                        u.slave.setFMUstate(state)
                        u.slave.freeFMUstate(state)
                    current = None
                    one_pass(t, h, corrector=True)
                else:
                    one_pass(t, h)
                row = data[done]
                row[0] = t + h if k == n_steps - 1 else start + (k + 1) * step
                for r in recorders:
                    r.sample(row)
                done += 1
                if progress is not None:
                    progress(k + 1, n_steps)
                if latch.signum:
                    raise _interrupted(latch.signum, float(row[0]), result())
        except (FMICallException, _UnitError) as exc:
            if isinstance(exc, FMICallException):  # from fmpy's own wrappers: the unit is `current`
                exc = _UnitError(current or order[0], exc.function, exc.status)
            u, status = exc.unit, _status_name(exc.status)
            what = f"{u.instance_name} ({u.path.name})"
            if phase == "initialization":
                message = f"{what} failed in initialization at t = {t!r} s: {exc.function} returned {status}"
            else:
                message = f"{what} returned {status} from {exc.function} at t = {t!r} s"
            raise CoSimulationError(f"{message}: {_reason(u)}", result()) from None
        return result()
    finally:
        for u in opened.values():
            u.close()


def _status_name(status: int) -> str:
    return STATUS[status] if 0 <= status < len(STATUS) else f"status {status}"


def _interrupted(signum: int, t: float, rows: np.ndarray) -> InterruptedRunError:
    try:
        name = signal.Signals(signum).name
    except ValueError:
        name = f"signal {signum}"
    return InterruptedRunError(f"stopped by {name} at t = {t!r} s", rows, signum)


def _groups(opened: Mapping[str, FmuUnit], connections: Sequence[Connection]) -> list[_Group]:
    pairs: dict[tuple[str, str], list[tuple[str, str]]] = {}
    seen_targets: set[str] = set()
    for c in connections:
        su, sv = Connection.split(c.source)
        tu, tv = Connection.split(c.target)
        for unit, var, role in ((su, sv, "source"), (tu, tv, "target")):
            if unit not in opened:
                raise ValueError(
                    f"connection {c.source} -> {c.target}: unknown unit {unit!r} (units: {sorted(opened)})"
                )
            v = opened[unit].variable(var)
            if v.type != "Real":
                raise ValueError(
                    f"connection {c.source} -> {c.target}: {unit}.{var} is {v.type}; "
                    "only Real connections are supported"
                )
            want = "output" if role == "source" else "input"
            if v.causality != want:
                raise ValueError(
                    f"connection {c.source} -> {c.target}: {unit}.{var} is an {v.causality}, not an {want}"
                )
        if c.target in seen_targets:
            raise ValueError(f"input {c.target} is connected twice")
        seen_targets.add(c.target)
        pairs.setdefault((su, tu), []).append((sv, tv))
    return [_Group(opened[s], opened[t], p) for (s, t), p in pairs.items()]


def _recorders(opened: Mapping[str, FmuUnit], outputs: Sequence[str]) -> list[_Recorder]:
    per_unit: dict[str, tuple[list[str], list[int]]] = {}
    for col, ref in enumerate(outputs, start=1):
        unit, var = Connection.split(ref)
        if unit not in opened:
            raise ValueError(f"output {ref}: unknown unit {unit!r} (units: {sorted(opened)})")
        if opened[unit].variable(var).type != "Real":
            raise ValueError(f"output {ref} is not a Real variable")
        names, cols = per_unit.setdefault(unit, ([], []))
        names.append(var)
        cols.append(col)
    return [_Recorder(opened[u], names, cols) for u, (names, cols) in per_unit.items()]
