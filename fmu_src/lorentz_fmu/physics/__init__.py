"""The physics of the charged satellite, free of FMI and of host libraries.

Plain functions of plain floats and tuples, in SI units, citing the report's equations
("(20)") or the book they come from. Standard library only: this package runs inside the
FMUs (a test imports it with numpy, scipy, fmpy and matplotlib blocked). Nothing here
imports from the rest of ``lorentz_fmu``.
"""
