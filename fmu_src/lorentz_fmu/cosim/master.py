"""A fixed-step co-simulation master for FMI 2.0 CS FMUs, on fmpy's FMU2Slave.

    units = {"attitude": "build/RigidBodyAttitude.fmu", "torque": "build/LorentzTorque.fmu"}
    result = simulate(units, coupling("equatorial"), stop=300.0, step=0.1,
                      parameters={"torque": {"Q": 1.0}}, outputs=["attitude.wz", "torque.MX"])

(:func:`lorentz_fmu.api.simulate` is the same with fmpy's keywords.) A run is the steps of
:class:`Master`: open, initialize, then per communication step the scheme's exchange,
step and (predictor-corrector) predict/correct, record; close.

- Initialization: every instance enters Initialization Mode, then the connections are
  propagated (as often as there are instances, which settles any acyclic chain of direct
  feedthrough) so that every input sees its source's initial output before the first
  step. Unlike fmpy's ``simulate_ssp``, no input starts at zero.
- Stepping: Gauss-Seidel in the order of ``units`` (default: each instance takes its inputs
  from the newest outputs, then steps) or Jacobi (all inputs from the outputs at t).
- Coupling scheme (``scheme``): see :mod:`lorentz_fmu.cosim.schemes`; "auto" takes the
  predictor-corrector wherever the instances allow it.
- Results: a structured numpy array, ``time`` first (a row at the start time, then one per
  step, or per ``output_every`` steps and the last), then ``instance.variable`` columns,
  which ``fmpy.util.write_csv`` and ``fmpy.util.plot_result`` accept.
- Failure: an instance's Discard, Error or Fatal from any call (instantiation,
  initialization, get, set, doStep, state save and restore) stops the run with
  :class:`CoSimulationError`, naming the instance (and its FMU), the time and the
  instance's logged reason; it carries the rows so far. Every instance is freed, whatever
  happens; one that answered Error or Fatal is not terminated (the FMI 2.0 state machine
  allows only fmi2FreeInstance then).
- Interruption: with ``interrupt`` (a :class:`SignalLatch`), a signal ends the run at the
  next step boundary with :class:`InterruptedRunError`, which carries the rows so far.
- Memory: the rows are held in memory; a run that would need more than
  ``MAX_RESULT_BYTES`` is refused before any FMU is loaded.

The exchange uses preallocated ctypes arrays (:class:`RealBuffer`): a connection group's
values go from the source's fmi2GetReal to the target's fmi2SetReal through one array.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

import numpy as np
from fmpy.fmi1 import FMICallException

from .connections import Connection, Link, resolve
from .errors import (
    CoSimulationError,
    InstanceCallError,
    NoLatch,
    SignalLatch,
    interrupted,
    reason,
    status_name,
)
from .instance import FmuInstance
from .schemes import Ramp, make_scheme

ALGORITHMS = ("gauss-seidel", "jacobi")
# The result is one in-memory array (the API's contract; fmpy.util's writers and plots take
# it whole), so a run whose rows would not fit is refused up front rather than failing in
# numpy or, worse, swapping. 2 GiB is 3.3e7 rows of the reference scenario's 16 columns.
MAX_RESULT_BYTES = 2 * 1024**3

Parameters = Mapping[str, Mapping[str, float | int | bool]]


def _check(instance: FmuInstance, function: str, status: int) -> None:
    if status > 1:  # worse than fmi2Warning
        raise InstanceCallError(instance, function, status)


class Group:
    """The Real connections from one source instance into one target instance, through one
    shared array."""

    def __init__(self, source: FmuInstance, target: FmuInstance, pairs: list[tuple[str, str]]):
        self.source, self.target = source, target
        self.outputs = source.real_buffer([s for s, _ in pairs])
        self.inputs = target.real_buffer([t for _, t in pairs], values=self.outputs.values)

    def fetch(self) -> None:
        status = self.outputs.read()
        if status > 1:
            raise InstanceCallError(self.source, "fmi2GetReal", status)

    def deliver(self) -> None:
        status = self.inputs.write()
        if status > 1:
            raise InstanceCallError(self.target, "fmi2SetReal", status)

    def transfer(self) -> None:
        self.fetch()
        self.deliver()


class Recorder:
    """Outputs of one instance copied into columns of the result at each sample."""

    def __init__(self, instance: FmuInstance, names: list[str], columns: list[int]):
        self.instance, self.columns = instance, np.array(columns)
        self.outputs = instance.real_buffer(names)

    def sample(self, row: np.ndarray) -> None:
        _check(self.instance, "fmi2GetReal", self.outputs.read())
        row[self.columns] = self.outputs.view


def _size(n_bytes: float) -> str:
    for unit, scale in (("TiB", 2**40), ("GiB", 2**30), ("MiB", 2**20)):
        if n_bytes >= scale:
            return f"{n_bytes / scale:.3g} {unit}"
    return f"{n_bytes:.0f} B"


def result_rows(start: float, stop: float, step: float, every: int = 1) -> float:
    """[1] The rows a run records: its initial row and one per ``every`` communication steps,
    the last step always included (inf if the count overflows)."""
    n = (stop - start) / step
    if not math.isfinite(n):
        return math.inf
    return -(-max(1, math.ceil(n - 1e-9)) // every) + 1


def steps_per_output(interval: float, step: float) -> int:
    """[1] The communication steps per recorded row for an output interval [s]; ValueError
    unless ``interval`` is a positive whole multiple of ``step`` [s] (to 1e-9 of a step)."""
    k = interval / step if math.isfinite(interval) and interval > 0.0 else math.nan
    if not (math.isfinite(k) and k >= 1.0 - 1e-9 and abs(k - round(k)) <= 1e-9 * k):
        raise ValueError(
            f"output interval = {interval!r} s must be a positive whole multiple of the step = {step!r} s"
        )
    return round(k)


def check_result_size(start: float, stop: float, step: float, n_outputs: int, every: int = 1) -> int:
    """[1] The rows a run records (one per ``every`` steps); ValueError with the row count and
    the memory when they would take more than ``MAX_RESULT_BYTES``."""
    rows = result_rows(start, stop, step, every)
    n_bytes = rows * (n_outputs + 1) * 8.0
    if n_bytes > MAX_RESULT_BYTES:
        count = f"{rows} rows" if math.isfinite(rows) else "more rows than a float can count"
        raise ValueError(
            f"stop = {stop!r} s with step = {step!r} s from start = {start!r} s is {count} of "
            f"{n_outputs + 1} columns, {_size(n_bytes)} of memory, more than the "
            f"{_size(MAX_RESULT_BYTES)} a run may record: "
            "take a larger step or output interval, an earlier stop or fewer outputs"
        )
    return int(rows)


class Master:
    """One fixed-step run of connected FMU instances; :meth:`run` does it all.

    The arguments are checked here, before any FMU is loaded; see :func:`simulate`."""

    def __init__(
        self,
        units: Mapping[str, str | Path],
        connections: Sequence[Connection],
        *,
        start: float,
        stop: float,
        step: float,
        parameters: Parameters | None = None,
        outputs: Sequence[str] | None = None,
        algorithm: str = "gauss-seidel",
        scheme: str = "auto",
        progress: Callable[[int, int], None] | None = None,
        interrupt: SignalLatch | None = None,
        output_every: int = 1,
    ):
        if algorithm not in ALGORITHMS:
            raise ValueError(f"algorithm = {algorithm!r} is not one of {ALGORITHMS}")
        if scheme not in ("hold", "extrapolate", "predictor-corrector", "auto"):
            raise ValueError(
                f"scheme = {scheme!r} is not one of ('hold', 'extrapolate', 'predictor-corrector', 'auto')"
            )
        if not (math.isfinite(step) and step > 0.0):
            raise ValueError(f"step = {step!r} s must be positive and finite")
        if not (math.isfinite(start) and math.isfinite(stop) and stop > start):
            raise ValueError(f"stop = {stop!r} s must be finite and after start = {start!r} s")
        if start + step == start:
            raise ValueError(
                f"step = {step!r} s is below the resolution of the time near start = {start!r} s"
            )
        self.parameters: Parameters = parameters or {}
        for name in self.parameters:
            if name not in units:
                raise ValueError(f"parameters given for unknown unit {name!r} (units: {sorted(units)})")
        sources = dict.fromkeys(c.source for c in connections)
        self.outputs = list(outputs) if outputs is not None else list(sources)
        for ref in self.outputs:
            if self.outputs.count(ref) > 1:
                raise ValueError(f"output {ref} is listed twice")
        if isinstance(output_every, bool) or not isinstance(output_every, int) or output_every < 1:
            raise ValueError(f"output_every = {output_every!r} must be a whole number of steps, at least 1")
        self.output_every = output_every
        n_rows = check_result_size(start, stop, step, len(self.outputs), output_every)
        self.n_steps = int(result_rows(start, stop, step)) - 1
        self.units, self.connections = dict(units), list(connections)
        self.start, self.stop, self.step_size = start, stop, step
        self.algorithm, self.scheme_name = algorithm, scheme
        self._gauss_seidel = algorithm == "gauss-seidel"
        self.progress, self.latch = progress, interrupt if interrupt is not None else NoLatch()
        self._dtype = np.dtype([("time", np.float64)] + [(o, np.float64) for o in self.outputs])
        self._data = np.zeros((n_rows, len(self.outputs) + 1))
        self.rows = 0  # rows recorded
        self.time = start  # the start of the step under way
        self.instances: dict[str, FmuInstance] = {}

    def result(self) -> np.ndarray:
        """The rows recorded so far as records (a complete run's without a second copy)."""
        rows = self._data[: self.rows].view(self._dtype)[:, 0]
        return rows if self.rows == len(self._data) else rows.copy()

    # --- the steps of a run -------------------------------------------------------------
    def open(self) -> None:
        """Instantiate every FMU, parse the connections and outputs, choose the scheme."""
        for name, path in self.units.items():
            try:
                self.instances[name] = FmuInstance(path, name)
            except Exception as exc:  # whatever fmpy or the FMU raises: name the instance
                raise CoSimulationError(
                    f"{name} ({Path(path).name}) could not be instantiated: {exc}", self.result()
                ) from None
        links = resolve(self.instances, self.connections)
        self.groups = self._groups(links)
        self.recorders = self._recorders()
        self.order = list(self.instances.values())
        self.scheme = make_scheme(self.scheme_name, self.instances, links)
        into = {id(i): [g for g in self.groups if g.target is i] for i in self.order}
        self._into = into
        ramps_of = {id(i): [r for r in self.scheme.ramps if r.instance is i] for i in self.order}
        # what each instance's part of a pass needs, in Gauss-Seidel order
        self._plan = [(i, into[id(i)], ramps_of[id(i)]) for i in self.order]

    def initialize(self) -> None:
        """Set up, set the parameters, propagate the initial outputs, record the start row."""
        for i in self.order:
            try:
                i.setup_experiment(self.start, self.stop)
                i.set(dict(self.parameters.get(i.instance_name, {})))
                i.enter_initialization_mode()
            except FMICallException as exc:
                raise InstanceCallError(i, exc.function, exc.status) from None
        for _ in self.order:
            self.exchange()
        for i in self.order:
            try:
                i.exit_initialization_mode()
            except FMICallException as exc:
                raise InstanceCallError(i, exc.function, exc.status) from None
        self.exchange()  # outputs may change when initialization ends
        self.record(self.start)

    def exchange(self) -> None:
        """Every connection's values from its source to its target."""
        for g in self.groups:
            g.transfer()

    def step(self, t: float, step: float, corrector: bool = False) -> None:
        """One pass: every instance gets its inputs (and rates) and steps from t by ``step`` [s]."""
        gauss_seidel = self._gauss_seidel
        if not gauss_seidel:
            # Jacobi: every output is read before any input is set (with direct feedthrough,
            # reading after setting would make it Gauss-Seidel).
            for g in self.groups:
                g.fetch()
            for g in self.groups:
                g.deliver()
        for instance, inputs, ramps in self._plan:
            if gauss_seidel:
                for g in inputs:
                    g.transfer()
            for ramp in ramps:
                ramp.set_rates(step, corrector)
            status = instance.do_step_status(t, step)
            if status > 1:  # worse than fmi2Warning
                raise InstanceCallError(instance, "fmi2DoStep", status)

    def save_states(self) -> list[object]:
        """Every instance's FMU state, in order (for :meth:`restore_states`)."""
        states = []
        for i in self.order:
            try:
                states.append(i.get_state())
            except FMICallException as exc:
                raise InstanceCallError(i, exc.function, exc.status) from None
        return states

    def restore_states(self, states: list[object]) -> None:
        """Roll every instance back to (and free) the states of :meth:`save_states`."""
        for i, state in zip(self.order, states, strict=True):
            try:
                i.set_state(state)
                i.free_state(state)
            except FMICallException as exc:
                raise InstanceCallError(i, exc.function, exc.status) from None

    def predict(self, ramps: Sequence[Ramp]) -> None:
        """The inputs the instances would see at the end of the step, kept by each ramp."""
        for ramp in ramps:
            for g in self._into[id(ramp.instance)]:
                g.transfer()
            ramp.read_prediction()

    def record(self, t: float) -> None:
        """A result row at time t [s] from the instances' outputs now."""
        row = self._data[self.rows]
        row[0] = t
        for r in self.recorders:
            r.sample(row)
        self.rows += 1

    def close(self) -> None:
        """Terminate (where allowed) and free every instance."""
        for i in self.instances.values():
            i.close()

    def run(self) -> np.ndarray:
        """Open, initialize, step to the stop time, close: the result array."""
        phase = "initialization"
        try:
            self.open()
            try:
                self.initialize()
                phase = "step"
                if self.latch.signum:
                    raise interrupted(self.latch.signum, self.time, self.result())
                self.step_to_stop()
            except InstanceCallError as exc:
                i, status = exc.instance, status_name(exc.status)
                what = f"{i.instance_name} ({i.path.name})"
                if phase == "initialization":
                    message = (
                        f"{what} failed in initialization at t = {self.time!r} s: "
                        f"{exc.function} returned {status}"
                    )
                else:
                    message = f"{what} returned {status} from {exc.function} at t = {self.time!r} s"
                raise CoSimulationError(f"{message}: {reason(i)}", self.result()) from None
            return self.result()
        finally:
            self.close()

    def step_to_stop(self) -> None:
        """Every communication step from the start to the stop time; every ``output_every``-th
        recorded, and the last, and the one an interruption stops after."""
        latch, n_steps, start, step = self.latch, self.n_steps, self.start, self.step_size
        advance, every = self.scheme.advance, self.output_every
        for k in range(n_steps):
            self.time = t = start + k * step
            last = k == n_steps - 1
            this_step = min(step, self.stop - t) if last else step  # the last ends at stop
            advance(self, t, this_step)
            end = t + this_step if last else start + (k + 1) * step
            recorded = last or (k + 1) % every == 0
            if recorded:
                self.record(end)
            if self.progress is not None:
                self.progress(k + 1, n_steps)
            if latch.signum:
                if not recorded:  # the rows so far end where the run stopped
                    self.record(end)
                raise interrupted(latch.signum, float(self._data[self.rows - 1, 0]), self.result())

    # --- parsing, once ------------------------------------------------------------------
    def _groups(self, links: Sequence[Link]) -> list[Group]:
        pairs: dict[tuple[str, str], list[tuple[str, str]]] = {}
        for link in links:
            pairs.setdefault((link.source, link.target), []).append((link.output, link.input))
        return [Group(self.instances[s], self.instances[t], p) for (s, t), p in pairs.items()]

    def _recorders(self) -> list[Recorder]:
        per_instance: dict[str, tuple[list[str], list[int]]] = {}
        for col, ref in enumerate(self.outputs, start=1):
            name, var = Connection.split(ref)
            if name not in self.instances:
                raise ValueError(f"output {ref}: unknown unit {name!r} (units: {sorted(self.instances)})")
            if self.instances[name].variable(var).type != "Real":
                raise ValueError(f"output {ref} is not a Real variable")
            names, cols = per_instance.setdefault(name, ([], []))
            names.append(var)
            cols.append(col)
        return [Recorder(self.instances[n], names, cols) for n, (names, cols) in per_instance.items()]


def simulate(
    units: Mapping[str, str | Path],
    connections: Sequence[Connection],
    stop: float,
    step: float,
    parameters: Parameters | None = None,
    outputs: Sequence[str] | None = None,
    start: float = 0.0,
    algorithm: str = "gauss-seidel",
    progress: Callable[[int, int], None] | None = None,
    scheme: str = "auto",
    interrupt: SignalLatch | None = None,
    master_class: type[Master] | None = None,
    output_every: int = 1,
) -> np.ndarray:
    """The result array of a run from ``start`` to ``stop`` [s] with communication step ``step`` [s].

    ``units`` maps instance names to FMU files, in Gauss-Seidel order. ``outputs`` lists
    "instance.variable" columns to record (default: every connected source). ``progress``
    is called as progress(k, n) after step k of n. ``interrupt``: once its ``signum`` is
    non-zero, the run ends at the next step boundary with :class:`InterruptedRunError`.
    ``master_class``: a subclass of :class:`Master` that steps otherwise (the native engine's).
    ``output_every``: record a row every that many steps (and the last; default every step).
    """
    return (master_class or Master)(
        units,
        connections,
        start=start,
        stop=stop,
        step=step,
        parameters=parameters,
        outputs=outputs,
        algorithm=algorithm,
        scheme=scheme,
        progress=progress,
        interrupt=interrupt,
        output_every=output_every,
    ).run()
