"""The figure of a coupled run, at orbit scale: the spin axis (its drift from the start with
the trend, its right ascension and declination), the spin and transverse rates, the torque
in N and in B and the field magnitude.

The spin (about 0.6 Hz for the reference spinner) and the nutation are far faster than what
a page can show for an orbit, let alone a month, so every series is drawn as a band (min to
max per time bin, about :data:`BINS` bins across the figure) around its bin mean; a series
with a few samples per bin is drawn as a line. The spin axis comes from
:mod:`lorentz_fmu.derived`, as in the CSV. Needs matplotlib (not part of the FMUs' runtime).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .derived import source_columns, spin_axis

BINS = 300  # time bins across the figure: about 2 px each at its width
_TIME_UNITS = ((3 * 86400.0, 86400.0, "d"), (4 * 3600.0, 3600.0, "h"), (600.0, 60.0, "min"), (0.0, 1.0, "s"))


def plot_columns(torque: str = "torque", attitude: str = "attitude") -> list[str]:
    """[1] The result columns :func:`plot_coupled` draws (one instance may be both, as in
    ChargedSpacecraft)."""
    cols = [f"{torque}.{v}" for v in ("Mx", "My", "Mz", "MX", "MY", "MZ", "B")] + source_columns(attitude)
    cols += [f"{attitude}.{v}" for v in ("wx", "wy")]  # the transverse rate
    return list(dict.fromkeys(cols))


def _bins(n: int) -> np.ndarray | None:
    """Start indices of about BINS bins of n rows, or None when there are too few rows to bin."""
    if n < 4 * BINS:
        return None
    return np.unique(np.linspace(0, n, BINS + 1).astype(int)[:-1])


def envelope(
    t: np.ndarray, y: np.ndarray, starts: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """[units of t, then of y] Per bin (rows ``starts[i]`` to ``starts[i + 1]``): the mean
    time, the mean, the minimum and the maximum of y."""
    counts = np.diff(np.append(starts, len(y)))
    return (
        np.add.reduceat(t, starts) / counts,
        np.add.reduceat(y, starts) / counts,
        np.minimum.reduceat(y, starts),
        np.maximum.reduceat(y, starts),
    )


def _means(t: np.ndarray, y: np.ndarray, starts: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
    """(t, y) averaged per bin, or as they are without bins."""
    return (t, y) if starts is None else envelope(t, y, starts)[:2]


def _band(ax, t: np.ndarray, y: np.ndarray, starts: np.ndarray | None, label: str, color=None) -> None:
    """y against t: the line, or per bin the min-max band and the mean."""
    if starts is None:
        ax.plot(t, y, lw=0.9, label=label, color=color)
        return
    tm, mean, lo, hi = envelope(t, y, starts)
    (line,) = ax.plot(tm, mean, lw=0.9, label=label, color=color)
    ax.fill_between(tm, lo, hi, color=line.get_color(), alpha=0.25, lw=0)


def _duration(seconds: float) -> str:
    """'2.4 h', '20 s': a bin's width in words."""
    scale, unit = next((s, u) for above, s, u in _TIME_UNITS[1:] if seconds > above / 4)
    return f"{seconds / scale:.3g} {unit}"


def _rate(slope_deg_per_s: float, span_s: float) -> str:
    per, unit = (
        (86400.0, "day")
        if span_s > 3 * 86400.0
        else (5989.0, "orbit of 5989 s")
        if span_s > 3000.0
        else (1.0, "s")
    )
    return f"trend {slope_deg_per_s * per:.3g} deg/{unit}"


def _about(y: np.ndarray, name: str, unit: str, small: float) -> tuple[np.ndarray, str]:
    """y and its axis label; y less its first value when it varies by less than ``small``
    (the label gives that value): tick labels of 1e-7 deg on 89.7 deg are unreadable."""
    finite = y[np.isfinite(y)]
    if len(finite) and np.ptp(finite) < small:
        return y - finite[0], f"{name} − {finite[0]:.7g}\n[{unit}]"
    return y, f"{name}\n[{unit}]"


def plot_coupled(
    result: np.ndarray, path: str | Path, torque: str = "torque", attitude: str = "attitude", title: str = ""
) -> Path:
    """[1] Write an eight-panel PNG of a coupled run (columns of :func:`plot_columns`) and
    return its path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t_s = np.asarray(result["time"], dtype=np.float64)
    span = float(t_s[-1] - t_s[0]) if len(t_s) else 0.0
    scale, t_unit = next((s, u) for above, s, u in _TIME_UNITS if span > above)
    t = t_s / scale
    starts = _bins(len(t))
    spin = spin_axis(result, attitude)
    col = {
        v: np.asarray(result[f"{torque}.{v}"], dtype=np.float64) for v in ("Mx", "My", "Mz", "MX", "MY", "MZ")
    }
    w = {v: np.asarray(result[f"{attitude}.{v}"], dtype=np.float64) for v in ("wx", "wy")}

    fig, axes = plt.subplots(8, 1, figsize=(10, 16), sharex=True)
    ax = axes[0]
    drift = spin["spin_drift"]
    _band(ax, t, drift, starts, "angle of the spin axis (H in N) from its start")
    if len(t) > 2 and np.isfinite(drift).all():
        slope, offset = np.polyfit(t_s - t_s[0], drift, 1)  # deg/s, deg
        ax.plot(t, offset + slope * (t_s - t_s[0]), "k--", lw=0.8, label=_rate(slope, span))
    ax.set_ylabel("spin-axis drift\n[deg]")
    ax.legend(loc="upper left", fontsize="small")
    # RA is unwrapped for display (atan2 wraps it at 0/360 deg; near a pole it turns fast)
    ra = np.degrees(np.unwrap(np.radians(spin["spin_ra"])))
    series = [
        (ra, "spin-axis RA", "deg", 1e-3),
        (spin["spin_dec"], "spin-axis Dec", "deg", 1e-3),
        (spin["spin_rate"], "spin rate\nW·H/|H|", "rad/s", 1e-4),
        (np.hypot(w["wx"], w["wy"]), "transverse rate\n√(wx²+wy²)", "rad/s", 0.0),
    ]
    for ax, (y, name, unit, small) in zip(axes[1:5], series, strict=True):
        y, label = _about(y, name, unit, small)
        _band(ax, t, y, starts, name)
        ax.set_ylabel(label)
    # In N the components vary at orbit scale (their bin means are what turns H); in B the
    # transverse ones turn with the spin, so B shows the axial torque and the transverse one.
    magnitude = np.sqrt(col["MX"] ** 2 + col["MY"] ** 2 + col["MZ"] ** 2)  # the same in B
    ax = axes[5]
    for v in ("MX", "MY", "MZ"):
        ax.plot(*_means(t, col[v], starts), lw=0.9, label=v)
    _band(ax, t, magnitude, starts, "|M|", color="k")
    ax.set_ylabel("torque in N\n[N·m]")
    ax = axes[6]
    _band(ax, t, np.hypot(col["Mx"], col["My"]), starts, "√(Mx²+My²)", color="tab:purple")
    _band(ax, t, col["Mz"], starts, "Mz (about the spin axis)", color="tab:green")
    ax.set_ylabel("torque in B\n[N·m]")
    for ax in axes[5:7]:
        ax.legend(loc="upper left", ncol=4, fontsize="small")
    _band(axes[7], t, np.asarray(result[f"{torque}.B"], dtype=np.float64) * 1e6, starts, "|B|")
    axes[7].set_ylabel("field |B|\n[µT]")
    axes[7].set_xlabel(f"time [{t_unit}]")
    for ax in axes:
        ax.grid(alpha=0.3)
    banded = (
        f"bands: min to max per {_duration(span / len(starts))}, line: mean" if starts is not None else ""
    )
    fig.suptitle("\n".join(x for x in (title, banded) if x), fontsize="medium")
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path
