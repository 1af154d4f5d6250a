"""The co-simulation master (host side: fmpy and numpy, never bundled into an FMU).

- :mod:`.instance`: one FMU instance by variable name (:class:`FmuInstance`).
- :mod:`.connections`: connections, and the coupling of this project's pair.
- :mod:`.schemes`: hold, extrapolate, predictor-corrector.
- :mod:`.master`: :class:`Master` and :func:`simulate` (the master's own keywords).
- :mod:`.dispatch`: :func:`simulate` with ``engine`` (python, native, auto): what this exports.
- :mod:`.errors`: how a run ends early.
- :mod:`.engines`: other engines (libcosim; the native C loop) on the same result convention.

The public entry point with fmpy's keywords is :mod:`lorentz_fmu.api`.
"""

from .connections import FRAMES, STATE_OUTPUTS, Connection, coupling
from .dispatch import simulate
from .engines.native import ENGINES
from .errors import CoSimulationError, InterruptedRunError, SignalLatch
from .instance import STATUS, FmuInstance, LogRecord, RealBuffer
from .master import ALGORITHMS, MAX_RESULT_BYTES, Master, check_result_size, result_rows, steps_per_output
from .schemes import SCHEMES

__all__ = [
    "ALGORITHMS",
    "ENGINES",
    "FRAMES",
    "MAX_RESULT_BYTES",
    "SCHEMES",
    "STATE_OUTPUTS",
    "STATUS",
    "CoSimulationError",
    "Connection",
    "FmuInstance",
    "InterruptedRunError",
    "LogRecord",
    "Master",
    "RealBuffer",
    "SignalLatch",
    "check_result_size",
    "coupling",
    "result_rows",
    "simulate",
    "steps_per_output",
]
