""":func:`simulate` with a choice of engine: the Python :class:`~.master.Master` (the
readable reference, the default) or the C loop of :mod:`.engines.native` (the same bits,
for native FMUs)."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

import numpy as np

from .connections import Connection
from .engines.native import NativeMaster, choose_engine
from .errors import SignalLatch
from .master import Parameters
from .master import simulate as simulate_python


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
    engine: str = "python",
    output_every: int = 1,
) -> np.ndarray:
    """The result array of :func:`lorentz_fmu.cosim.master.simulate` (see there), stepped by
    ``engine``: "python", "native" (every unit a native FMU; the C loop, bit-identical) or
    "auto" (native when every unit is a native FMU and the engine can be built)."""
    native = choose_engine(engine, units) == "native"
    return simulate_python(
        units,
        connections,
        stop=stop,
        step=step,
        parameters=parameters,
        outputs=outputs,
        start=start,
        algorithm=algorithm,
        progress=progress,
        scheme=scheme,
        interrupt=interrupt,
        master_class=NativeMaster if native else None,
        output_every=output_every,
    )
