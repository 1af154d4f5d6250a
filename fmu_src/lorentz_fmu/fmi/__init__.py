"""The FMI seam: variable tables, pythonfmu slaves and the modelDescription completion.

The slave modules import ``pythonfmu`` (bundled by pythonfmu into every FMU) and the
physics through relative imports, so that inside an FMU they use the copy of the
physics bundled in ``resources/``, never a ``lorentz_fmu`` installed on the host.
"""
