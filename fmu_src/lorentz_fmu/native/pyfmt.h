/* Python's repr() of a float, so that the native units log the Python units' messages. */
#ifndef LORENTZ_PYFMT_H
#define LORENTZ_PYFMT_H

#define PY_REPR_SIZE 40

/* Writes repr(x) into buf (at least PY_REPR_SIZE chars): shortest round-trip digits,
 * fixed notation for 1e-4 <= |x| < 1e16 (with ".0" when integral), else "1.5e-05" style. */
char *py_repr(double x, char *buf);
/* "(a, b, c)" of n floats into buf (at least n * (PY_REPR_SIZE + 2) + 3 chars). */
char *py_tuple(const double *x, int n, char *buf);

#endif
