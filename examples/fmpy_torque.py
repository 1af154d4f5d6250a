"""The LorentzTorque unit alone with fmpy: the torque on the reference spinner held at a
fixed attitude and spin, over one orbit, with a charge of 1 C (a large charge, to see it).

    python examples/fmpy_torque.py   # after `lorentz-fmu build`
"""

import numpy as np
from fmpy import simulate_fmu


def torque_over_an_orbit(fmu: str = "build/LorentzTorque.fmu", charge: float = 1.0) -> np.ndarray:
    """Structured array (time [s], Mx, My, Mz [N.m], B [T], r [m]) over one orbit."""
    inputs = np.array(
        [(0.0, 0.0, 0.0, 0.0, 1.0, 0.01, 0.02, 3.56)],
        dtype=[("time", float)] + [(n, float) for n in ("q1", "q2", "q3", "q4", "wx", "wy", "wz")],
    )
    return simulate_fmu(
        fmu,
        stop_time=5989.0,
        output_interval=10.0,
        input=inputs,
        start_values={"Q": charge},
        output=["Mx", "My", "Mz", "B", "r"],
    )


if __name__ == "__main__":
    result = torque_over_an_orbit()
    peak, b = np.abs(result["Mz"]).max(), result["B"]
    print(f"{len(result)} rows; |Mz| up to {peak:.3e} N.m; |B| from {b.min():.3e} to {b.max():.3e} T")
