"""lorentz-fmu: FMI 2.0 co-simulation units for a charged satellite's attitude dynamics.

Conventions, stated once and kept everywhere:

- N is the equatorial frame (X to the vernal equinox, Z to the north pole), inertial;
  upper-case axis letters (X, Y, Z) are components in N.
- B is the body frame of principal axes; lower-case letters (x, y, z) are components in B.
- The attitude quaternion q = (q1, q2, q3, q4) has its scalar part LAST and unit norm.
  ``A(q)`` (Shuster's matrix, :func:`lorentz_fmu.physics.attitude.dcm`) maps N components to B:
  ``v_B = A(q) v_N``.
- SI units everywhere, inside and at the FMU boundary.

Standard library only in the modules the FMUs bundle (everything but ``cli``, ``build``
and modules that say otherwise): the FMUs need nothing but a Python interpreter.
"""

__version__ = "0.1.0"
