"""Before/after bit identity of the master: the reference spinner (Q = 1 C) over 300 s at
0.1 s, every frame x scheme x algorithm, saved by one version of the code and compared
bit for bit by another (for refactors that must not change a single result).

    python benchmarks/bit_identity.py save before.npz      # on the old code
    python benchmarks/bit_identity.py compare before.npz   # on the new code; exit 1 if any differ
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import numpy as np
from lorentz_fmu.build import build_all
from lorentz_fmu.cosim import STATE_OUTPUTS, coupling, simulate

COLUMNS = [f"attitude.{v}" for v in STATE_OUTPUTS] + [
    f"torque.{v}" for v in ("MX", "MY", "MZ", "Mx", "My", "Mz")
]


def results(fmu_dir: Path) -> dict[str, np.ndarray]:
    units = {"attitude": fmu_dir / "RigidBodyAttitude.fmu", "torque": fmu_dir / "LorentzTorque.fmu"}
    out = {}
    for frame in ("equatorial", "body"):
        for scheme in ("hold", "extrapolate", "predictor-corrector", "auto"):
            for algorithm in ("gauss-seidel", "jacobi"):
                r = simulate(
                    units,
                    coupling(frame),
                    stop=300.0,
                    step=0.1,
                    parameters={"torque": {"Q": 1.0}},
                    outputs=COLUMNS,
                    algorithm=algorithm,
                    scheme=scheme,
                )
                assert list(r.dtype.names) == ["time", *COLUMNS]
                out[f"{frame}|{scheme}|{algorithm}"] = np.asarray(r.tolist())
    return out


def main() -> int:
    mode, file = sys.argv[1], sys.argv[2]
    with tempfile.TemporaryDirectory() as tmp:
        build_all(tmp)
        new = results(Path(tmp))
    if mode == "save":
        np.savez(file, **new)
        print(f"saved {len(new)} runs to {file}")
        return 0
    old = np.load(file)
    differing = 0
    for key, rows in new.items():
        same = old[key].shape == rows.shape and np.array_equal(old[key].view(np.uint64), rows.view(np.uint64))
        print(f"{key:45s} {rows.shape[0]} rows, bit-identical: {same}")
        differing += not same
    print(f"{differing} of {len(new)} runs differ")
    return 1 if differing else 0


if __name__ == "__main__":
    sys.exit(main())
