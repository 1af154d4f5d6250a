"""The figure of a coupled run: torque in B and in N, body rates, quaternion, the drift of
the angular momentum's direction and the field magnitude.
Needs matplotlib (not part of the FMUs' runtime)."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def plot_columns(torque: str = "torque", attitude: str = "attitude") -> list[str]:
    """The result columns :func:`plot_coupled` draws."""
    return [f"{torque}.{v}" for v in ("Mx", "My", "Mz", "MX", "MY", "MZ", "B")] + [
        f"{attitude}.{v}" for v in ("wx", "wy", "wz", "q1", "q2", "q3", "q4", "HX", "HY", "HZ")
    ]


def plot_coupled(
    result: np.ndarray, path: str | Path, torque: str = "torque", attitude: str = "attitude", title: str = ""
) -> Path:
    """Write a seven-panel PNG of a coupled run and return its path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = result["time"]
    scale, t_unit = (3600.0, "h") if t[-1] > 4 * 3600 else (60.0, "min") if t[-1] > 600 else (1.0, "s")
    q = np.column_stack([result[f"{attitude}.{v}"] for v in ("q1", "q2", "q3", "q4")])
    # What the torque does to the spin axis shows in the direction of H in N (torque-free,
    # it stays put; the body axis itself nutates around it).
    H = np.column_stack([result[f"{attitude}.{v}"] for v in ("HX", "HY", "HZ")])
    H /= np.linalg.norm(H, axis=1)[:, None]
    drift = np.degrees(np.arccos(np.clip(H @ H[0], -1.0, 1.0)))
    panels = [
        ("torque in B [N·m]", [(result[f"{torque}.{v}"], v) for v in ("Mx", "My", "Mz")]),
        ("torque in N [N·m]", [(result[f"{torque}.{v}"], v) for v in ("MX", "MY", "MZ")]),
        ("wx, wy [rad/s]", [(result[f"{attitude}.{v}"], v) for v in ("wx", "wy")]),
        ("spin rate wz [rad/s]", [(result[f"{attitude}.wz"], "wz")]),
        ("quaternion [1]", [(q[:, i], f"q{i + 1}") for i in range(4)]),
        ("H direction drift [deg]", [(drift, "angle of H from H(0), in N")]),
        ("field |B| [µT]", [(result[f"{torque}.B"] * 1e6, "|B|")]),
    ]
    fig, axes = plt.subplots(len(panels), 1, figsize=(9, 14), sharex=True)
    for ax, (label, series) in zip(axes, panels, strict=True):
        for y, name in series:
            ax.plot(t / scale, y, label=name, lw=0.8)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        if len(series) > 1:
            ax.legend(loc="upper left", ncol=len(series), fontsize="small")
    axes[-1].set_xlabel(f"time [{t_unit}]")
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
