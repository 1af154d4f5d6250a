"""Derived outputs a user reads: the spin axis (the direction of the angular momentum H in
the equatorial frame N) as right ascension and declination, its drift from the first row,
and the spin rate about it. Computed here only; the CSV writer, the figure and the sweep use it.

Host side only (numpy): the FMUs never import it.
"""

from __future__ import annotations

import numpy as np

# column suffix -> (unit, description), in the order with_derived appends them
DERIVED: dict[str, tuple[str, str]] = {
    "spin_ra": ("deg", "right ascension of H in N, in [0, 360)"),
    "spin_dec": ("deg", "declination of H in N, in [-90, 90]"),
    "spin_drift": ("deg", "angle of H from its direction at the first row"),
    "spin_rate": ("rad/s", "W . H/|H| = 2 T_rot/|H|, the rate about the spin axis"),
}
# the attitude columns they are computed from
SOURCES = ("HX", "HY", "HZ", "T_rot")


def derived_columns(attitude: str = "attitude") -> list[str]:
    """[1] The names of the columns :func:`with_derived` appends, ``attitude.spin_ra`` etc."""
    return [f"{attitude}.{name}" for name in DERIVED]


def source_columns(attitude: str = "attitude") -> list[str]:
    """[1] The result columns :func:`spin_axis` needs."""
    return [f"{attitude}.{name}" for name in SOURCES]


def _columns(result: np.ndarray, attitude: str) -> list[np.ndarray]:
    names = result.dtype.names or ()
    missing = [c for c in source_columns(attitude) if c not in names]
    if missing:
        raise KeyError(
            f"the spin axis needs the columns {', '.join(source_columns(attitude))}; "
            f"the result lacks {', '.join(missing)} (record them as outputs)"
        )
    return [np.asarray(result[c], dtype=np.float64) for c in source_columns(attitude)]


def spin_axis(result: np.ndarray, attitude: str = "attitude") -> dict[str, np.ndarray]:
    """[deg, deg, deg, rad/s] The spin axis of every row of ``result`` (a structured array
    with the ``attitude`` instance's HX, HY, HZ and T_rot columns).

    - ``spin_ra`` [deg]: right ascension of H in N, atan2(HY, HX), wrapped to [0, 360)
      (near the poles it is ill-conditioned; the figure unwraps it for display);
    - ``spin_dec`` [deg]: declination of H, atan2(HZ, hypot(HX, HY)), in [-90, 90];
    - ``spin_drift`` [deg]: the angle between H and H at the first row,
      atan2(|H0 x H|, H0 . H), which resolves angles down to round-off (the arccos of the
      dot product loses everything below about 1e-6 deg);
    - ``spin_rate`` [rad/s]: the rate about the spin axis, W . H/|H| = 2 T_rot/|H| (since
      2 T = W . H). Without torque it is constant (T and |H| are), unlike |W|, which
      nutation modulates: its change is the torque's effect on the spin.

    A row with H = 0 has NaN angles and spin rate; an empty result gives empty arrays.
    """
    hx, hy, hz, t_rot = _columns(result, attitude)
    H = np.column_stack([hx, hy, hz])
    with np.errstate(invalid="ignore", divide="ignore"):
        norm = np.linalg.norm(H, axis=1)
        zero = norm == 0.0
        ra = np.degrees(np.arctan2(hy, hx)) % 360.0
        dec = np.degrees(np.arctan2(hz, np.hypot(hx, hy)))
        if len(H):
            h0 = H[0] / norm[0] if norm[0] > 0.0 else np.full(3, np.nan)
            u = H / norm[:, None]
            drift = np.degrees(np.arctan2(np.linalg.norm(np.cross(h0, u), axis=1), u @ h0))
        else:
            drift = np.zeros(0)
        rate = 2.0 * t_rot / norm
    ra[zero] = dec[zero] = drift[zero] = rate[zero] = np.nan
    return {
        "spin_ra": ra,
        "spin_dec": dec,
        "spin_drift": drift,
        "spin_rate": rate,
    }


def with_derived(result: np.ndarray, attitude: str = "attitude") -> np.ndarray:
    """[1] A copy of ``result`` with the :func:`spin_axis` columns appended as
    ``attitude.spin_ra``, ``attitude.spin_dec``, ``attitude.spin_drift`` [deg] and
    ``attitude.spin_rate`` [rad/s] (columns already present are recomputed in place)."""
    values = spin_axis(result, attitude)
    names = list(result.dtype.names or ())
    new = [c for c in derived_columns(attitude) if c not in names]
    dtype = np.dtype([(n, result.dtype[n]) for n in names] + [(c, np.float64) for c in new])
    out = np.empty(result.shape, dtype=dtype)
    for n in names:
        out[n] = result[n]
    for key, column in zip(DERIVED, derived_columns(attitude), strict=True):
        out[column] = values[key]
    return out


def is_derived(ref: str) -> bool:
    """[1] Whether ``ref`` ("attitude.spin_ra") names a derived column, not an FMU variable."""
    return ref.partition(".")[2] in DERIVED


def recorded_outputs(outputs: list[str]) -> list[str]:
    """[1] The FMU outputs to record for ``outputs``: each derived column replaced by the
    columns it is computed from (order kept, each once)."""
    recorded: dict[str, None] = {}
    for ref in outputs:
        instance = ref.partition(".")[0]
        for column in source_columns(instance) if is_derived(ref) else [ref]:
            recorded.setdefault(column)
    return list(recorded)


def derivable(result: np.ndarray) -> list[str]:
    """[1] The instances whose spin-axis source columns are all in ``result``."""
    names = set(result.dtype.names or ())
    instances = dict.fromkeys(n.partition(".")[0] for n in names if "." in n)
    return [i for i in instances if all(c in names for c in source_columns(i))]


def finish(result: np.ndarray, outputs: list[str] | None = None) -> np.ndarray:
    """[1] ``result`` with the derived columns of every :func:`derivable` instance appended;
    with ``outputs``, only ``time`` and those columns, in that order (a recorded source
    column not asked for is dropped)."""
    for instance in derivable(result):
        result = with_derived(result, instance)
    if outputs is None:
        return result
    missing = [o for o in outputs if o not in (result.dtype.names or ())]
    if missing:
        raise KeyError(f"the result has no column {', '.join(missing)}")
    columns = ["time", *outputs]
    out = np.empty(result.shape, dtype=[(c, result.dtype[c]) for c in columns])
    for c in columns:
        out[c] = result[c]
    return out
