"""Parameter studies: plan runs of a scenario over some of its parameters, run each one
(serially, or one Dask task each), and summarize every run into one row of a table.

    from lorentz_fmu.study import Study, parse_vary, plan
    study = Study.from_scenario("examples/reference_spinner.toml", stop_time=600.0, step_size=0.5)
    points = plan([parse_vary("torque.Q=logspace:-6:0:7"), parse_vary("torque.torque_model=1,2")])
    rows = study.run(points, out="study.csv", workers=2)   # in a script: under `if __name__ == "__main__":`

A SPEC (``--vary unit.var=SPEC``) is one of:

- a list ``v1,v2,...`` (one value is a list of one); integer literals stay integers;
- ``linspace:lo:hi:n``: n evenly spaced values from lo to hi, both included;
- ``logspace:a:b:n``: n values 10**a ... 10**b, evenly spaced in the exponent;
- ``uniform:lo:hi`` or ``loguniform:lo:hi``: random draws, one per sample (``samples``);
- any of these followed by a space and a unit the parameter accepts (``linspace:0:90:7 deg``,
  ``7000,7500 km``; see docs/usage.md): the values are in that unit, the table's in SI.

The lists and ranges make a grid (every combination). The random parameters are drawn
together, ``samples`` times, from ``random.Random(seed)`` (the same seed, the same draws);
with a grid as well, every grid point runs with every sample.

Each row: ``run`` (a stable id made from the parameters), the varied parameters, the
summary (:data:`SUMMARY`) and ``status`` ("ok" or "failed: reason"). The CSV is appended to
as runs finish, so an interrupted study keeps what it has; running it again skips the runs
already done ("ok"; failed ones run again). A sidecar ``<out>.study.json`` records what made
the study (scenario file, FMUs, stop, step, fixed parameters): a different study writing to
the same file is refused, not mixed in.

Host side only (numpy, optional dask.distributed and pyarrow): the FMUs never import it.
"""

from __future__ import annotations

import csv
import hashlib
import itertools
import json
import math
import os
import random
import tempfile
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .scenario import ScenarioError

Number = float | int
Point = dict[str, Number | str]  # "torque.Q" -> value, in the declared unit or as text "30 deg"
Row = dict[str, object]

# The summary columns of a row, each with its unit in the name.
SUMMARY = ("drift_deg", "spin_rate_change_rad_s", "peak_torque_Nm", "wall_s")
SPEC_KINDS = ("list", "linspace", "logspace", "uniform", "loguniform")
RANDOM_KINDS = ("uniform", "loguniform")
ATTITUDE_MODELS = ("RigidBodyAttitude", "ChargedSpacecraft")  # the units with H in N
TORQUE_MODELS = ("LorentzTorque", "ChargedSpacecraft")  # the units with the torque in N


class StudyError(ScenarioError):
    """A study that cannot be planned or run (bad --vary, a mismatching earlier study)."""


def _number(text: str, where: str) -> Number:
    s = text.strip()
    try:
        return int(s) if s.lstrip("+-").isdigit() else float(s)
    except ValueError:
        raise StudyError(f"{where}: {text!r} is not a number") from None


@dataclass(frozen=True)
class Axis:
    """One varied parameter: ``name`` ("unit.var"), the SPEC's ``kind`` and its numbers."""

    name: str
    kind: str
    args: tuple[Number, ...]
    text: str = ""
    unit: str = ""  # the values' unit ("" for the parameter's declared unit)

    @property
    def is_random(self) -> bool:
        return self.kind in RANDOM_KINDS

    def _with_unit(self, value: Number) -> Number | str:
        return f"{value!r} {self.unit}" if self.unit else value

    def values(self) -> list[Number | str]:
        """The grid values of a list, linspace or logspace axis (as text with the unit, if any)."""
        if self.kind == "list":
            return [self._with_unit(v) for v in self.args]
        lo, hi, n = self.args
        grid = [float(v) for v in np.linspace(lo, hi, int(n))]
        # Python's pow of a whole exponent gives the decimal power exactly (1e-05, not 9.99...e-06)
        return [self._with_unit(10.0**v if self.kind == "logspace" else v) for v in grid]

    def draw(self, rng: random.Random) -> Number | str:
        """One random value of a uniform or loguniform axis."""
        lo, hi = self.args
        if self.kind == "uniform":
            return self._with_unit(rng.uniform(lo, hi))
        return self._with_unit(math.exp(rng.uniform(math.log(lo), math.log(hi))))


def parse_vary(text: str) -> Axis:
    """``"unit.var=SPEC"`` -> :class:`Axis` (see the module's docstring for SPEC);
    :class:`StudyError` naming the option, the value and what is valid."""
    where = f"--vary {text!r}"
    name, eq, spec = text.partition("=")
    unit, dot, var = name.strip().partition(".")
    if not eq or not dot or not unit or not var or not spec.strip():
        raise StudyError(f"{where}: expected unit.var=SPEC, e.g. torque.Q=1e-6,1e-3,1")
    name, spec = name.strip(), spec.strip()
    spec, _, unit = spec.partition(" ")
    unit = unit.strip()
    kind, colon, rest = spec.partition(":")
    if not colon:
        values = tuple(_number(v, where) for v in spec.split(","))
        return Axis(name, "list", values, text, unit)
    if kind not in SPEC_KINDS[1:]:
        raise StudyError(
            f"{where}: unknown SPEC kind {kind!r} (kinds: a list a,b,c, {', '.join(SPEC_KINDS[1:])})"
        )
    parts = rest.split(":")
    if kind in RANDOM_KINDS:
        if len(parts) != 2:
            raise StudyError(f"{where}: {kind} takes lo:hi, e.g. {kind}:1e-6:1")
        lo, hi = (float(_number(p, where)) for p in parts)
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise StudyError(f"{where}: {kind} needs finite lo < hi, got lo = {lo!r}, hi = {hi!r}")
        if kind == "loguniform" and lo <= 0:
            raise StudyError(f"{where}: loguniform needs 0 < lo < hi, got lo = {lo!r}")
        return Axis(name, kind, (lo, hi), text, unit)
    if len(parts) != 3:
        raise StudyError(f"{where}: {kind} takes lo:hi:n, e.g. {kind}:-6:0:7")
    lo, hi = (float(_number(p, where)) for p in parts[:2])
    n = _number(parts[2], where)
    if not (isinstance(n, int) and n >= 1):
        raise StudyError(f"{where}: the number of values n = {parts[2]!r} must be a whole number >= 1")
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise StudyError(f"{where}: {kind} needs finite ends, got {lo!r} and {hi!r}")
    return Axis(name, kind, (lo, hi, n), text, unit)


def plan(axes: Sequence[Axis], samples: int | None = None, seed: int = 0) -> list[Point]:
    """The runs of a study, in order: the grid of the list/range axes (the last axis varies
    fastest), crossed with ``samples`` joint draws of the random axes (seeded)."""
    names = [a.name for a in axes]
    if not axes:
        raise StudyError("a study needs at least one --vary")
    for n in names:
        if names.count(n) > 1:
            raise StudyError(f"--vary {n}: the parameter is varied twice")
    randoms = [a for a in axes if a.is_random]
    if randoms and not samples:
        raise StudyError(f"--vary {randoms[0].text!r}: random values need --samples N (N >= 1)")
    if samples is not None and samples < 1:
        raise StudyError(f"--samples {samples}: must be >= 1")
    if samples and not randoms:
        raise StudyError(
            f"--samples {samples}: no --vary draws random values (uniform:lo:hi, loguniform:lo:hi)"
        )
    grid_axes = [a for a in axes if not a.is_random]
    rng = random.Random(seed)
    draws = [{a.name: a.draw(rng) for a in randoms} for _ in range(samples or 1)]
    points = []
    for combo in itertools.product(*(a.values() for a in grid_axes)):
        fixed = dict(zip((a.name for a in grid_axes), combo, strict=True))
        for d in draws:
            point = {**fixed, **d}
            points.append({n: point[n] for n in names})
    return points


def run_key(point: Mapping[str, Number | str]) -> str:
    """The text that identifies a run: its parameters, full precision, in their order."""
    return ";".join(f"{k}={v!r}" for k, v in point.items())


def run_id(point: Mapping[str, Number | str]) -> str:
    """A short stable id of a run (the same parameters, the same id in every study)."""
    return hashlib.sha1(run_key(point).encode()).hexdigest()[:10]


@dataclass(frozen=True)
class FmuFile:
    """An FMU's bytes, to be written where a worker can load it (it may not share our disk)."""

    name: str
    sha256: str
    data: bytes = field(repr=False)

    @classmethod
    def read(cls, path: str | Path) -> FmuFile:
        data = Path(path).read_bytes()
        return cls(Path(path).name, hashlib.sha256(data).hexdigest(), data)

    def materialize(self) -> Path:
        """The FMU as a file on this machine, written once per content into the temp folder."""
        folder = Path(tempfile.gettempdir()) / "lorentz-fmu-sweep" / self.sha256[:16]
        path = folder / self.name
        if not path.is_file():
            folder.mkdir(parents=True, exist_ok=True)
            fd, tmp = tempfile.mkstemp(dir=folder, suffix=".part")
            with os.fdopen(fd, "wb") as f:
                f.write(self.data)
            os.replace(tmp, path)  # atomic: a worker beside us sees all of it or nothing
        return path


@dataclass(frozen=True)
class Job:
    """Everything a run needs but its varied parameters (picklable: it goes to the workers)."""

    units: dict[str, str]  # instance -> FMU path on the client
    connections: tuple
    start: float
    stop: float
    step: float
    start_values: dict[str, Number]  # the scenario's fixed parameters, "unit.var" -> value
    outputs: tuple[str, ...]
    algorithm: str
    scheme: str
    engine: str
    attitude: str
    torque: str | None
    output_every: int = 1  # communication steps per recorded row (the last step always recorded)


def summarize(result: np.ndarray, attitude: str, torque: str | None) -> dict[str, float]:
    """The summary of one run: the spin axis's final drift from its initial direction
    [deg], the spin rate's change over the run [rad/s], the largest |torque| [N.m] (NaN
    without a torque unit). ``wall_s`` is the caller's."""
    from .derived import spin_axis

    axis = spin_axis(result, attitude=attitude)
    drift, rate = np.asarray(axis["spin_drift"]), np.asarray(axis["spin_rate"])
    peak = math.nan
    if torque is not None:
        M = np.column_stack([result[f"{torque}.{c}"] for c in ("MX", "MY", "MZ")])
        peak = float(np.max(np.linalg.norm(M, axis=1)))
    return {
        "drift_deg": float(drift[-1]),
        "spin_rate_change_rad_s": float(rate[-1] - rate[0]),
        "peak_torque_Nm": peak,
    }


def _reason(exc: BaseException) -> str:
    """One line for the status column: the exception's type and first line."""
    text = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def run_one(
    job: Job, point: Mapping[str, Number | str], files: Mapping[str, FmuFile] | None = None, interrupt=None
) -> Row:
    """One run of ``job`` at ``point``, as a row (never raises for a failing run: its status
    says why; a signal through ``interrupt`` does raise). ``files``: the FMUs as bytes, for
    a worker that does not share the client's disk (else the job's paths are used)."""
    from .api import simulate
    from .cosim import InterruptedRunError

    started = time.perf_counter()
    summary = dict.fromkeys(SUMMARY[:-1], math.nan)
    try:
        units = {n: f.materialize() for n, f in files.items()} if files else job.units
        values: dict[str, Any] = {**job.start_values, **point}  # a point's text ("30 deg") as api takes it
        result = simulate(
            units,
            list(job.connections),
            start_time=job.start,
            stop_time=job.stop,
            step_size=job.step,
            start_values=values,
            output=list(job.outputs),
            algorithm=job.algorithm,
            scheme=job.scheme,
            engine=job.engine,
            interrupt=interrupt,
            output_interval=f"{job.output_every} steps",
        )
        summary = summarize(result, job.attitude, job.torque)
        status = "ok"
    except InterruptedRunError:
        raise
    except Exception as exc:  # the run's failure is its row's result, not the study's
        status = f"failed: {_reason(exc)}"
    return {
        "run": run_id(point),
        **point,
        **summary,
        "wall_s": time.perf_counter() - started,
        "status": status,
    }


def _flatten(parameters: Mapping[str, Mapping[str, Any]]) -> dict[str, Any]:
    return {f"{unit}.{k}": v for unit, table in parameters.items() for k, v in table.items()}


def _as_declared(values: Mapping[str, Any], variables: Mapping[str, Mapping]) -> dict[str, Any]:
    """``values`` as their parameters are declared: a Real's as a float (``--set torque.d=2``
    is 2.0), an Integer's whole float as an int (linspace:1:2:2 gives 1 and 2)."""
    out = {}
    for k, v in values.items():
        kind = variables[k.partition(".")[0]][k.partition(".")[2]].type
        whole = isinstance(v, float) and v.is_integer()
        out[k] = float(v) if kind == "Real" else int(v) if kind == "Integer" and whole else v
    return out


def _sha256(path: str | Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


@dataclass
class Study:
    """A scenario made ready to sweep: the job the runs share and what identifies the study."""

    job: Job
    identity: dict[str, object]  # what makes the study's runs comparable (see Record)
    variables: dict[str, dict] = field(repr=False, default_factory=dict)  # unit -> name -> fmpy variable
    displays: dict[str, dict] = field(repr=False, default_factory=dict)  # unit -> declared -> display units

    def check(self, points: Sequence[Point]) -> list[Point]:
        """``points`` in the parameters' declared units, a Real's values as floats (``1`` and
        ``1.0`` are one run; "30 deg" is 0.5235987755982988); refuses, before anything runs,
        a varied name that is no parameter of the units, a unit it does not accept or a value
        of the wrong type. A value out of a parameter's range is the run's failure (the unit
        says why)."""
        from .quantities import to_declared

        points = [dict(p) for p in points]
        for name in points[0] if points else ():
            unit, _, var = name.partition(".")
            if unit not in self.variables:
                raise StudyError(f"--vary {name}: unknown unit {unit!r} (units: {', '.join(self.variables)})")
            v = self.variables[unit].get(var)
            if v is None:
                raise StudyError(f"--vary {name}: unit {unit!r} has no variable {var!r}")
            if v.causality != "parameter":
                raise StudyError(f"--vary {name}: {name} is an {v.causality}, not a parameter")
            for p in points:
                value = p[name]
                if isinstance(value, str):
                    if v.type != "Real":
                        raise StudyError(f"--vary {name}: {value!r}: a unit applies to a Real parameter only")
                    accepts = self.displays[unit].get(v.unit or "", {})
                    try:
                        value = p[name] = to_declared(f"--vary {name}", value, v.unit or "", accepts)
                    except ValueError as exc:
                        raise StudyError(str(exc)) from None
                if v.type == "Integer" and not float(value).is_integer():
                    raise StudyError(f"--vary {name}: {value!r} is not a whole number ({name} is an Integer)")
                if v.type == "Real" and not math.isfinite(value):
                    raise StudyError(f"--vary {name}: {value!r} must be finite")
        return [_as_declared(p, self.variables) for p in points]

    def display(self, name: str, unit: str) -> tuple[float, float]:
        """(factor, offset) of ``unit`` ("deg") for the parameter ``name`` ("torque.inc"):
        the value in that unit is factor * value + offset; (1, 0) for "" or a unit it does not
        accept (the study's check has refused those already)."""
        from .quantities import accepted_units

        instance, _, var = name.partition(".")
        v = self.variables.get(instance, {}).get(var)
        if not unit or v is None:
            return 1.0, 0.0
        accepts = accepted_units(v.unit or "", self.displays[instance].get(v.unit or "", {}))
        return accepts.get(unit, (1.0, 0.0))

    @classmethod
    def from_scenario(
        cls,
        path: str | Path,
        *,
        stop_time: float | None = None,
        step_size: float | None = None,
        sets: Sequence[str] = (),
        start_values: Mapping[str, Number] | None = None,
        native: bool = False,
        engine: str = "python",
        scheme: str | None = None,
        output_interval: str | None = None,
        build_dir: str | Path = "build",
    ) -> Study:
        """Read a TOML scenario (or .ssp), apply ``stop_time``/``step_size`` [s], the
        command line's ``sets`` ("unit.var=value") and ``start_values`` ({"torque.Q": 1.0}),
        build the units if needed and check it all, once, on this machine.
        ``output_interval`` ("10 min", "100 steps"; default the file's, else every step):
        the rows each run records, from which its summary is made (the final drift and spin
        rate are exact, the last step is always recorded; the peak torque is the largest
        recorded one)."""

        from . import scenario as scn
        from .api import apply_start_values, open_scenario, prepare_scenario
        from .cosim.engines.native import choose_engine
        from .derived import source_columns

        sc = open_scenario(path, build_dir=build_dir)
        try:
            scn.apply_overrides(sc, stop_time, step_size, list(sets), output_interval)
            sc.scheme = scheme or sc.scheme
            apply_start_values(sc, start_values)
            prepare_scenario(sc, build_dir=build_dir, native=native)
            kinds = {n: Path(p).stem for n, p in sc.units.items()}
            attitude = next((n for n, k in kinds.items() if k in ATTITUDE_MODELS), None)
            torque = next((n for n, k in kinds.items() if k in TORQUE_MODELS), None)
            if attitude is None:
                raise StudyError(
                    f"{path}: a study summarizes the spin axis of a {' or '.join(ATTITUDE_MODELS)} unit; "
                    "this scenario has none"
                )
            wanted = source_columns(attitude)
            if torque is not None:
                wanted += [f"{torque}.{v}" for v in ("MX", "MY", "MZ")]
            sc.outputs = list(dict.fromkeys([*sc.outputs, *wanted]))
            scn.validate(sc)
            variables, displays = scn._descriptions(sc.units)
            try:
                engine = choose_engine(engine, sc.units)
            except ValueError as exc:
                raise StudyError(f"--engine {engine}: {exc}") from None
            units = {n: str(Path(p).resolve()) for n, p in sc.units.items()}
            job = Job(
                units=units,
                connections=tuple(sc.connections),
                start=sc.start,
                stop=sc.stop,
                step=sc.step,
                start_values=_as_declared(_flatten(sc.parameters), variables),
                outputs=tuple(sc.outputs),
                algorithm=sc.algorithm,
                scheme=sc.scheme,
                engine=engine,
                attitude=attitude,
                torque=torque,
                output_every=sc.output_every(),
            )
            identity = {
                "scenario": str(Path(path).resolve()),
                "scenario_sha256": _sha256(path),
                "fmus": {n: _sha256(p) for n, p in units.items()},
                "start": sc.start,
                "stop": sc.stop,
                "step": sc.step,
                "algorithm": sc.algorithm,
                "scheme": sc.scheme,
                "engine": engine,
                "output_every": job.output_every,
            }
            return cls(job, identity, variables, displays)
        finally:
            if sc.resources is not None:
                sc.resources.cleanup()  # type: ignore[attr-defined]

    def fmu_files(self) -> dict[str, FmuFile]:
        """The job's FMUs as bytes, to ship to workers."""
        return {n: FmuFile.read(p) for n, p in self.job.units.items()}

    def run(
        self,
        points: Sequence[Point],
        out: str | Path | None = None,
        *,
        workers: int = 1,
        scheduler: str | None = None,
        executor: str = "auto",
        progress: Callable[[int, int, int], None] | None = None,
        interrupt=None,
    ) -> list[Row]:
        """Run ``points`` and return their rows (plan order; fewer when ``interrupt``, a
        :class:`~lorentz_fmu.cosim.SignalLatch`, caught a signal between serial runs).
        ``out``: the CSV to append rows to as they finish (resumed if it holds this study's
        rows). ``executor``: "serial" (in this process), "dask" (a LocalCluster of
        ``workers`` processes, one thread each, or the running ``scheduler``'s cluster,
        "tcp://host:port"), or "auto": Dask unless ``workers`` is 1 with no scheduler and
        Dask is not installed.
        ``progress(done, total, failed)`` after every run."""
        if not points:
            raise StudyError("the study plans no runs")
        points = self.check(points)
        executor = choose_executor(executor, workers, scheduler)  # before any file is made
        varied = list(points[0])
        fixed = {k: v for k, v in self.job.start_values.items() if k not in varied}
        identity = {**self.identity, "varied": varied, "fixed": fixed}
        record = Record(Path(out), identity, varied) if out is not None else None
        done = record.done() if record else {}
        todo = [p for p in points if run_key(p) not in done]
        rows: dict[str, Row] = dict(done)
        failed = 0
        if progress:
            progress(len(points) - len(todo), len(points), 0)

        def finished(row: Row) -> None:
            nonlocal failed
            key = run_key({n: row[n] for n in varied})  # type: ignore[misc]
            rows[key] = row
            failed += row["status"] != "ok"
            if record:
                record.append(row)
            if progress:
                progress(len(points) - len(todo) + len(rows) - len(done), len(points), failed)

        if executor == "serial":
            for p in todo:
                if interrupt is not None and interrupt.signum:
                    break  # a signal between runs: stop here, the record has every finished run
                finished(run_one(self.job, p, interrupt=interrupt))
        elif todo:
            _run_dask(self, todo, workers, scheduler, finished)
        keys = [run_key(p) for p in points]
        ordered = [rows[k] for k in keys if k in rows]
        if record and len(ordered) == len(points):
            record.finish(ordered, [r for k, r in rows.items() if k not in set(keys)])
        return ordered


def dask_available() -> bool:
    try:
        import dask.distributed  # noqa: F401
    except ImportError:
        return False
    return True


def choose_executor(executor: str, workers: int, scheduler: str | None) -> str:
    """ "serial" or "dask": what ``executor`` ("auto", "serial", "dask") means with this many
    ``workers`` and this ``scheduler``; :class:`StudyError` where it cannot be."""
    if executor not in ("auto", "serial", "dask"):
        raise StudyError(f"executor {executor!r} must be auto, serial or dask")
    if not isinstance(workers, int) or workers < 1:
        raise StudyError(f"--workers {workers!r}: must be a whole number >= 1")
    if executor == "serial" and scheduler:
        raise StudyError("a serial study runs in this process; --scheduler needs Dask")
    if executor == "auto":
        executor = "serial" if workers == 1 and not scheduler and not dask_available() else "dask"
    if executor == "dask" and not dask_available():
        what = f"--scheduler {scheduler}" if scheduler else f"--workers {workers}"
        raise StudyError(
            f"{what} needs Dask (pip install 'lorentz-fmu[dask]'); --workers 1 runs serially without it"
        )
    return executor


def _run_dask(study: Study, todo: Sequence[Point], workers: int, scheduler: str | None, finished) -> None:
    """Every point one task; rows handed to ``finished`` as they complete. The FMUs go to
    every worker once, as bytes (a worker need not share the client's disk)."""
    import logging

    from dask.distributed import Client, LocalCluster, as_completed

    cluster = None
    if scheduler:
        try:
            client = Client(scheduler, timeout="10s")
        except OSError as exc:
            raise StudyError(f"--scheduler {scheduler}: cannot reach it ({exc})") from None
    else:
        cluster = LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            dashboard_address=":0",  # its HTTP server on a free port: 8787 may be taken
            silence_logs=logging.ERROR,
        )
        client = Client(cluster)
    try:
        [files] = client.scatter([study.fmu_files()], broadcast=True)
        tasks = {
            client.submit(run_one, study.job, p, files, key=f"lorentz-fmu-run-{run_id(p)}", pure=False): p
            for p in todo
        }
        for fut in as_completed(list(tasks)):
            p = tasks[fut]
            try:
                row = fut.result()
            except Exception as exc:  # the worker died (KilledWorker) or could not run the task
                row = {
                    "run": run_id(p),
                    **p,
                    **dict.fromkeys(SUMMARY, math.nan),
                    "status": f"failed: {_reason(exc)}",
                }
            finished(row)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def _cell(value: object) -> str:
    return repr(value) if isinstance(value, (int, float)) and not isinstance(value, bool) else str(value)


class Record:
    """A study's CSV, appended to row by row, and its sidecar ``<csv>.study.json``."""

    def __init__(self, path: Path, identity: Mapping[str, object], varied: Sequence[str]):
        self.path = path.with_suffix(".csv") if path.suffix.lower() == ".parquet" else path
        self.parquet = path if path.suffix.lower() == ".parquet" else None
        self.meta = self.path.with_name(self.path.name + ".study.json")
        self.identity = dict(identity)
        self.columns = ["run", *varied, *SUMMARY, "status"]
        self.varied = list(varied)
        if self.parquet is not None and not parquet_available():
            raise StudyError(
                f"--out {path}: writing Parquet needs pyarrow (pip install pyarrow); use --out {self.path}"
            )
        if not self.path.parent.is_dir():
            raise StudyError(f"--out {path}: the folder {self.path.parent} does not exist")

    def done(self) -> dict[str, Row]:
        """The rows of an earlier run of this study that succeeded; the file is rewritten to
        hold only those (a failed run runs again). A new study starts the file."""
        if not self.path.exists():
            self._write_meta()
            self._rewrite([])
            return {}
        if not self.meta.is_file():
            raise StudyError(
                f"--out {self.path}: the file exists and is no study's record (no {self.meta.name} "
                "beside it); pick another --out or remove it"
            )
        try:
            before = json.loads(self.meta.read_text())
        except (OSError, ValueError) as exc:
            raise StudyError(f"{self.meta}: cannot read the study's record: {exc}") from None
        changed = _differences(before, self.identity)
        if changed:
            said = "; ".join(changed[:3]) + ("; ..." if len(changed) > 3 else "")
            raise StudyError(
                f"--out {self.path} holds another study ({said}); pick another --out, or remove "
                f"{self.path} and {self.meta.name} to start again"
            )
        with open(self.path, newline="") as f:
            reader = csv.DictReader(f)
            if reader.fieldnames != self.columns:
                raise StudyError(f"--out {self.path}: its columns {reader.fieldnames} are not {self.columns}")
            rows = [self._parse(r) for r in reader if r.get("status") == "ok"]
        self._rewrite(rows)
        return {run_key({n: r[n] for n in self.varied}): r for r in rows}  # type: ignore[misc]

    def _parse(self, raw: Mapping[str, str]) -> Row:
        row: Row = {"run": raw["run"], "status": raw["status"]}
        for c in self.columns[1:-1]:
            row[c] = _number(raw[c], f"{self.path}: column {c}")
        return row

    def _write_meta(self) -> None:
        self.meta.write_text(json.dumps(self.identity, indent=1, sort_keys=True) + "\n")

    def _rewrite(self, rows: Iterable[Row]) -> None:
        tmp = self.path.with_name(self.path.name + ".part")
        with open(tmp, "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(self.columns)
            for r in rows:
                w.writerow([_cell(r[c]) for c in self.columns])
        os.replace(tmp, self.path)  # an interrupt never leaves half a file

    def append(self, row: Row) -> None:
        with open(self.path, "a", newline="") as f:
            csv.writer(f).writerow([_cell(row[c]) for c in self.columns])
            f.flush()

    def finish(self, ordered: Sequence[Row], others: Sequence[Row]) -> None:
        """The complete study, rewritten in plan order (earlier runs not in this plan after
        it), and as Parquet when asked for."""
        rows = [*ordered, *others]
        self._rewrite(rows)
        if self.parquet is not None:
            write_parquet(rows, self.columns, self.parquet)


def _differences(before: Mapping[str, object], now: Mapping[str, object]) -> list[str]:
    """What differs between two studies' records, a table's entries one by one
    ("stop: was 600.0, now 300.0", "fixed torque.d: was 1.0, now 2.0")."""
    said = []
    for k in sorted(set(before) | set(now)):
        a, b = before.get(k), now.get(k)
        if isinstance(a, dict) and isinstance(b, dict):
            said += [
                f"{k} {sub}: was {a.get(sub, '(unset)')!r}, now {b.get(sub, '(unset)')!r}"
                for sub in sorted(set(a) | set(b))
                if a.get(sub, "(unset)") != b.get(sub, "(unset)")
            ]
        elif a != b:
            said.append(f"{k}: was {a!r}, now {b!r}")
    return said


def parquet_available() -> bool:
    try:
        import pyarrow  # noqa: F401
    except ImportError:
        return False
    return True


def write_parquet(rows: Sequence[Row], columns: Sequence[str], path: str | Path) -> Path:
    """The rows as a Parquet file (needs pyarrow)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pa.table({c: [r[c] for r in rows] for c in columns})
    pq.write_table(table, str(path))
    return Path(path)


def read_csv(path: str | Path) -> list[Row]:
    """A study's CSV as rows, numbers parsed (the varied parameters and the summary)."""
    with open(path, newline="") as f:
        reader = csv.DictReader(f)
        return [
            {k: v if k in ("run", "status") else _number(v, f"{path}: column {k}") for k, v in r.items()}
            for r in reader
        ]


def plot_study(
    rows: Sequence[Row],
    varied: Sequence[str],
    path: str | Path,
    title: str = "",
    display: Mapping[str, tuple[str, float, float]] | None = None,
) -> Path:
    """A PNG of the summary against the first varied parameter (one line per value of the
    second when it takes a few values), log axes where the values span decades. ``display``:
    name -> (unit, factor, offset) to draw a parameter in the unit its SPEC was written in
    (:meth:`Study.display`), e.g. "torque.inc" -> ("deg", 57.29..., 0)."""
    shown_in = dict(display or {})

    def shown(name: str, value: object) -> float:
        _, factor, offset = shown_in.get(name, ("", 1.0, 0.0))
        return factor * float(value) + offset  # type: ignore[arg-type]

    def axis_label(name: str) -> str:
        unit = shown_in.get(name, ("", 1.0, 0.0))[0]
        return f"{name} [{unit}]" if unit else name

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ok = [r for r in rows if r["status"] == "ok"]
    x_name = varied[0]
    groups: dict[object, list[Row]] = {}
    second = varied[1] if len(varied) > 1 else None
    few = second is not None and len({r[second] for r in ok}) <= 8
    for r in ok:
        groups.setdefault(r[second] if second is not None and few else None, []).append(r)
    panels = [
        ("drift_deg", "spin-axis drift [deg]"),
        ("spin_rate_change_rad_s", "|spin-rate change| [rad/s]"),
        ("peak_torque_Nm", "peak |torque| [N.m]"),
    ]
    fig, axes = plt.subplots(1, 3, figsize=(13, 4))
    for ax, (col, label) in zip(axes, panels, strict=True):
        for key, group in sorted(groups.items(), key=lambda kv: str(kv[0])):
            group = sorted(group, key=lambda r: r[x_name])  # type: ignore[arg-type,return-value]
            x = np.array([shown(x_name, r[x_name]) for r in group], dtype=float)
            y = np.abs(np.array([r[col] for r in group], dtype=float))
            style = "o-" if len(varied) <= (2 if few else 1) else "o"
            text = f"{axis_label(second)} = {shown(second, key):.4g}" if few and second is not None else None
            ax.plot(x, y, style, ms=4, label=text)
        xs = np.array([shown(x_name, r[x_name]) for r in ok], dtype=float)
        ys = np.abs(np.array([r[col] for r in ok], dtype=float))
        if len(xs) and xs.min() > 0 and xs.max() > 100 * xs.min():
            ax.set_xscale("log")
        pos = ys[ys > 0]
        if len(pos) and pos.max() > 100 * pos.min():
            ax.set_yscale("log")
        ax.set_xlabel(axis_label(x_name))
        ax.set_title(label, fontsize=10)
        ax.grid(alpha=0.3)
        if few:
            ax.legend(fontsize=8)
    failed = len(rows) - len(ok)
    fig.suptitle((title + (f" ({failed} failed runs not drawn)" if failed else "")).strip(), fontsize=11)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)
