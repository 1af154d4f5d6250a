"""The public entry point: run connected FMUs, or a scenario file, from Python.

    from lorentz_fmu.api import coupling, simulate
    units = {"attitude": "build/RigidBodyAttitude.fmu", "torque": "build/LorentzTorque.fmu"}
    result = simulate(units, coupling(), stop_time=300.0, step_size=0.1,
                      start_values={"torque.Q": 1.0}, output=["attitude.wz", "torque.MX"])

    from lorentz_fmu.api import run_scenario
    result = run_scenario("examples/reference_spinner.toml", stop_time=60.0)

Keywords are fmpy's (``start_time``, ``stop_time``, ``step_size``, ``start_values``,
``output``), with the names of every FMU variable written ``instance.variable``, as in the
result's columns and the command line's ``--set``. Every result is a structured numpy array:
``time`` [s] first, a row at the start time and one per communication step, then the
``instance.variable`` columns (what ``fmpy.util.write_csv`` and ``plot_result`` take).

Host side only (fmpy, numpy): the FMUs never import it.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

import numpy as np

from .cosim import (
    ALGORITHMS,
    FRAMES,
    SCHEMES,
    STATE_OUTPUTS,
    Connection,
    CoSimulationError,
    InterruptedRunError,
    SignalLatch,
    coupling,
    steps_per_output,
)
from .cosim import simulate as _simulate
from .derived import finish, is_derived, recorded_outputs
from .fmi import MODEL_IDENTIFIERS as PYTHON_MODELS
from .scenario import NATIVE_SUBDIR, Scenario, ScenarioError, apply_overrides, set_shared, validate

__all__ = [
    "ALGORITHMS",
    "FRAMES",
    "SCHEMES",
    "STATE_OUTPUTS",
    "CoSimulationError",
    "Connection",
    "InterruptedRunError",
    "Scenario",
    "ScenarioError",
    "SignalLatch",
    "apply_start_values",
    "coupling",
    "open_scenario",
    "output_every",
    "prepare_scenario",
    "run_scenario",
    "simulate",
    "simulate_scenario",
]

StartValues = Mapping[str, float | int | bool]
Progress = Callable[[int, int], None]
PROJECT_MODELS = PYTHON_MODELS  # the FMUs `lorentz-fmu build` writes, in both builds


def split_start_values(
    start_values: StartValues | None, instances: Sequence[str]
) -> dict[str, dict[str, float | int | bool]]:
    """{"torque.Q": 1.0} -> {"torque": {"Q": 1.0}}; ValueError naming a key that is not
    ``instance.variable`` or names no instance of ``instances``."""
    nested: dict[str, dict[str, float | int | bool]] = {}
    for key, value in (start_values or {}).items():
        name, dot, var = str(key).partition(".")
        if not dot or not name or not var:
            raise ValueError(f"start_values key {key!r} is not of the form instance.variable")
        if name not in instances:
            raise ValueError(
                f"start_values key {key!r}: unknown instance {name!r} (instances: {', '.join(instances)})"
            )
        nested.setdefault(name, {})[var] = value
    return nested


def output_every(output_interval: float | str | None, step_size: float) -> int:
    """[1] Communication steps per result row for ``output_interval``: None (every step), a
    number of seconds (fmpy's meaning; a whole multiple of ``step_size`` [s]), or text:
    "60 s", "10 min", "1 h", "1 d", "100 steps". ValueError naming it otherwise."""
    from .quantities import parse_interval

    if output_interval is None:
        return 1
    amount, kind = parse_interval("output_interval", output_interval)
    return int(amount) if kind == "steps" else steps_per_output(amount, step_size)


def _with_derived(
    run: Callable[[Sequence[str] | None], np.ndarray], output: Sequence[str] | None
) -> np.ndarray:
    """``run(recorded)`` for ``output`` whose derived columns (attitude.spin_ra, ...) are
    computed from the recorded H and W; a failed run's rows get them too."""
    if output is None or not any(is_derived(o) for o in output):
        return run(output)
    try:
        return finish(run(recorded_outputs(list(output))), list(output))
    except CoSimulationError as exc:
        exc.result = finish(exc.result, list(output))
        raise


def simulate(
    units: Mapping[str, str | Path],
    connections: Sequence[Connection] | None = None,
    *,
    start_time: float = 0.0,
    stop_time: float,
    step_size: float,
    start_values: StartValues | None = None,
    output: Sequence[str] | None = None,
    algorithm: str = "gauss-seidel",
    scheme: str = "auto",
    interrupt: SignalLatch | None = None,
    progress: Progress | None = None,
    engine: str = "python",
    output_interval: float | str | None = None,
) -> np.ndarray:
    """The result array of a fixed-step run from ``start_time`` to ``stop_time`` [s].

    ``units``: instance name -> FMU file, in Gauss-Seidel order. ``connections``: default
    :func:`coupling()`, the LorentzTorque-RigidBodyAttitude pair as instances "torque" and
    "attitude" with the torque in the equatorial frame. ``start_values``: parameters as
    ``{"torque.Q": 1.0}``, a Real also as text with a unit, ``{"torque.inc": "25 deg"}``
    (docs/usage.md). ``output``: the "instance.variable" columns (default: every connected
    output), derived ones included (``attitude.spin_drift``, :mod:`lorentz_fmu.derived`).
    ``output_interval``: a row every that many seconds (a whole multiple of the step) or
    as text ("10 min", "100 steps"; :func:`output_every`); default every step. The start
    row and the stop row are always recorded. ``algorithm``: one of ``ALGORITHMS``;
    ``scheme``: one of ``SCHEMES`` or "auto". ``interrupt``: a :class:`SignalLatch` that
    ends the run at a step boundary (:class:`InterruptedRunError`); ``progress(k, n)`` is
    called after step k of n.
    ``engine``: "python" (default), "native" (the C loop, bit-identical; native FMUs only)
    or "auto" (native where every unit is a native FMU and a C compiler built the engine).

    A failing FMU raises :class:`CoSimulationError` (its ``result`` holds the rows so far).
    """
    every = output_every(output_interval, step_size)
    return _with_derived(
        lambda recorded: _simulate(
            units,
            coupling() if connections is None else connections,
            stop=stop_time,
            step=step_size,
            parameters=split_start_values(start_values, list(units)),
            outputs=recorded,
            start=start_time,
            algorithm=algorithm,
            scheme=scheme,
            progress=progress,
            interrupt=interrupt,
            engine=engine,
            output_every=every,
        ),
        output,
    )


def open_scenario(
    path: str | Path, *, build_dir: str | Path = "build", ssv: Mapping[str, str | Path] | None = None
) -> Scenario:
    """A scenario read from a TOML file or an .ssp package (``ssv``: component -> .ssv file
    replacing its parameters; .ssp only). An .ssp's FMUs are extracted into a folder that
    lives as long as the scenario (``scenario.resources.cleanup()`` removes it at once)."""
    from . import scenario

    if Path(path).suffix.lower() == ".ssp":
        from .ssp import load_ssp

        return load_ssp(path, ssv)
    if ssv:
        raise ScenarioError("--ssv applies to an .ssp package, not to a TOML scenario")
    return scenario.load(path, build_dir=build_dir)


def prepare_scenario(sc: Scenario, *, build_dir: str | Path = "build", native: bool = False) -> list[str]:
    """Make the scenario's project FMUs runnable: with ``native`` those of ``build_dir`` are
    replaced by their native (C) builds in ``build_dir/native``; the Python units there are
    (re)built when missing or stale, the native ones too (needs a C compiler; a unit that
    exists only natively, ChargedSpacecraft, is always native). Returns what was built, as
    words for a message ("units into build/", "native units into build/native/")."""
    from .build import ensure_built

    build_dir = Path(build_dir).resolve()
    native_dir = build_dir / NATIVE_SUBDIR
    ours = [n for n, p in sc.units.items() if Path(p).resolve().parent == build_dir]
    if native:
        for n in ours:
            if Path(sc.units[n]).stem in PROJECT_MODELS:
                sc.units[n] = native_dir / Path(sc.units[n]).name
    built = []
    if any(Path(p).resolve().parent == build_dir for p in sc.units.values()) and ensure_built(build_dir):
        built.append(f"units into {build_dir}/")
    if any(Path(p).resolve().parent == native_dir for p in sc.units.values()):
        from . import native_build

        if not native_build.native_is_current(native_dir):
            native_build.build_native(native_dir)
            built.append(f"native units into {native_dir}/ (with the C compiler)")
    return built


def simulate_scenario(
    sc: Scenario,
    *,
    interrupt: SignalLatch | None = None,
    progress: Progress | None = None,
    engine: str = "python",
) -> np.ndarray:
    """The result array of a scenario as it stands (see :func:`simulate`): its outputs, the
    derived ones computed from the recorded H and W."""
    kwargs = sc.run_kwargs()
    return _with_derived(
        lambda recorded: _simulate(progress=progress, interrupt=interrupt, engine=engine, **kwargs),
        sc.outputs or None,
    )


def apply_start_values(sc: Scenario, start_values: StartValues | None) -> Scenario:
    """The scenario with ``start_values`` (``{"torque.Q": 1.0}``) over its file's parameters;
    :class:`ScenarioError` naming a key that is not ``instance.variable`` of its units."""
    try:
        values = split_start_values(start_values, list(sc.units))
    except ValueError as exc:
        raise ScenarioError(str(exc)) from None
    for name, table in values.items():
        sc.parameters.setdefault(name, {}).update(table)
        set_shared(sc, name, table)  # an SSP package's shared set: to every unit that has it
    return sc


def run_scenario(
    path: str | Path,
    *,
    stop_time: float | None = None,
    step_size: float | None = None,
    start_values: StartValues | None = None,
    output: Sequence[str] | None = None,
    native: bool = False,
    build_dir: str | Path = "build",
    engine: str = "python",
    output_interval: float | str | None = None,
) -> np.ndarray:
    """The result array of a TOML scenario or an .ssp package, as ``lorentz-fmu simulate``
    computes it (without writing files): ``stop_time``, ``step_size`` [s],
    ``start_values`` (``{"torque.Q": 1.0}``, ``{"torque.inc": "25 deg"}``) and
    ``output_interval`` (as in :func:`simulate`) override the file; ``output`` replaces
    the file's columns (``instance.variable``, derived ones included), as
    ``simulate --output`` does; ``native`` runs the native builds of the project's FMUs;
    ``engine`` as in :func:`simulate`. A bad file or override raises
    :class:`ScenarioError` naming it."""
    sc = open_scenario(path, build_dir=build_dir)
    try:
        apply_overrides(sc, stop_time, step_size)
        apply_start_values(sc, start_values)
        if output is not None:
            sc.outputs = list(output)
        elif not sc.outputs:
            sc.outputs = list(dict.fromkeys(c.source for c in sc.connections))
        if output_interval is not None:
            apply_overrides(sc, output_interval=str(output_interval))
        prepare_scenario(sc, build_dir=build_dir, native=native)
        validate(sc)
        return simulate_scenario(sc, engine=engine)
    finally:
        if sc.resources is not None:
            sc.resources.cleanup()  # type: ignore[attr-defined]
