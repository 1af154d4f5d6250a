"""Run an SSP package in libcosim (the Open Simulation Platform's co-simulation library),
through libcosimpy, with its fixed-step algorithm.

libcosim exchanges values Jacobi-style: every unit steps on the inputs of the start of the
step. It applies the component-level parameter sets of the package and makes its own
initial exchange of connected values.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ..errors import CoSimulationError
from ..master import check_result_size


def simulate_libcosim(
    ssp: str | Path, stop: float, step: float, outputs: Sequence[str], output_every: int = 1
) -> np.ndarray:
    """Structured array (time [s], then the "component.variable" outputs), the driver's
    convention: a row at t = 0 (the values after libcosim's initialization) and one after
    each step, at t = step, 2 step, ..., stop; with ``output_every`` = k, one after every
    k-th step and the last (the values are read only then).

    A step libcosim refuses raises :class:`lorentz_fmu.cosim.CoSimulationError` with the rows so far."""
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    if not (math.isfinite(step) and step > 0.0):
        raise ValueError(f"step = {step!r} s must be positive and finite")
    if not (math.isfinite(stop) and stop >= step):
        raise ValueError(f"stop = {stop!r} s must be finite and at least one step = {step!r} s")
    if isinstance(output_every, bool) or not isinstance(output_every, int) or output_every < 1:
        raise ValueError(f"output_every = {output_every!r} must be a whole number of steps, at least 1")
    check_result_size(0.0, stop, step, len(outputs), output_every)
    step_ns = round(step * 1e9)  # libcosim counts time in integer nanoseconds
    if step_ns <= 0 or abs(step_ns * 1e-9 - step) > 1e-15 * max(1.0, step):
        raise ValueError(f"step = {step!r} s is not a whole number of nanoseconds")
    # A parameter set bound to several components (ChargedSpacecraftEnvironment.ssp) holds
    # names each unit lacks; libcosim ignores them, as SSP allows, with one warning per name.
    log_output_level(CosimLogLevel.ERROR)
    try:
        execution = CosimExecution.from_ssp_file(str(ssp), step_size=step_ns)
    finally:
        log_output_level(CosimLogLevel.WARNING)
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer)
    # libcosim initializes inside its first step, after which the last-value observer holds
    # the values at t = step; a time-series observer keeps the initialized ones (step 0).
    initial = CosimObserver.create_time_series()
    execution.add_observer(initial)
    index = {info.name.decode(): info.index for info in execution.slave_infos()}
    columns: list[tuple[str, int, int]] = []
    for ref in outputs:
        unit, _, var = ref.partition(".")
        if unit not in index:
            raise ValueError(f"output {ref}: no component {unit!r} in {ssp} (components: {sorted(index)})")
        found = [v.reference for v in execution.slave_variables(index[unit]) if v.name.decode() == var]
        if not found:
            raise ValueError(f"output {ref}: component {unit!r} has no variable {var!r}")
        columns.append((ref, index[unit], found[0]))
    real = CosimVariableType.REAL
    for _, slave, vr in columns:
        initial.start_time_series(slave, vr, real)
    n = round(stop / step)
    data = np.zeros(-(-n // output_every) + 1, dtype=[("time", float)] + [(o, float) for o in outputs])
    row = 1
    for k in range(1, n + 1):
        if not execution.step():
            recorded = row if k > 1 else 0  # a refused first step is a failed initialization: no row
            raise CoSimulationError(f"libcosim stopped at t = {(k - 1) * step!r} s", data[:recorded].copy())
        if k == 1:
            for name, slave, vr in columns:
                data[name][0] = _initial_value(initial, slave, vr)
                initial.stop_time_series(slave, vr, real)
        if k % output_every and k != n:
            continue
        data["time"][row] = execution.status().current_time * 1e-9
        for name, slave, vr in columns:
            data[name][row] = observer.last_real_values(slave, [vr])[0]
        row += 1
    return data


def _initial_value(observer, slave: int, vr: int) -> float:
    """The value the time-series observer recorded at step 0 (t = 0)."""
    # libcosimpy trims its sample lists at the first step number 0, so ask for two samples
    # from step 0: what comes back is step 0's alone.
    times, steps, values = observer.time_series_real_samples(slave, vr, from_step=0, sample_count=2)
    if not values or steps[0] != 0 or times[0] != 0:
        raise RuntimeError(f"libcosim recorded no initial value of slave {slave}, variable {vr}")
    return float(values[0])
