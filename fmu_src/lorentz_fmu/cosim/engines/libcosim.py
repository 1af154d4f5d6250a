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


def simulate_libcosim(ssp: str | Path, stop: float, step: float, outputs: Sequence[str]) -> np.ndarray:
    """Structured array (time [s], then the "component.variable" outputs) after each step,
    at t = step, 2 step, ..., stop (libcosim initializes inside its first step).

    A step libcosim refuses raises :class:`lorentz_fmu.cosim.CoSimulationError` with the rows so far."""
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    if not (math.isfinite(step) and step > 0.0):
        raise ValueError(f"step = {step!r} s must be positive and finite")
    if not (math.isfinite(stop) and stop >= step):
        raise ValueError(f"stop = {stop!r} s must be finite and at least one step = {step!r} s")
    check_result_size(0.0, stop, step, len(outputs))
    log_output_level(CosimLogLevel.WARNING)
    step_ns = round(step * 1e9)  # libcosim counts time in integer nanoseconds
    if step_ns <= 0 or abs(step_ns * 1e-9 - step) > 1e-15 * max(1.0, step):
        raise ValueError(f"step = {step!r} s is not a whole number of nanoseconds")
    execution = CosimExecution.from_ssp_file(str(ssp), step_size=step_ns)
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer)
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
    n = round(stop / step)
    data = np.zeros(n, dtype=[("time", float)] + [(o, float) for o in outputs])
    for k in range(n):
        if not execution.step():
            raise CoSimulationError(f"libcosim stopped at t = {k * step!r} s", data[:k].copy())
        data["time"][k] = execution.status().current_time * 1e-9
        for name, slave, vr in columns:
            data[name][k] = observer.last_real_values(slave, [vr])[0]
    return data
