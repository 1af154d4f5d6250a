"""README's "The driver in ten lines" runs as printed (and docs/usage.md shows the same code),
in a child process, with the FMUs of the test session in place of build/."""

import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from fmpy.util import read_csv

ROOT = Path(__file__).resolve().parents[2]


def code_block(markdown: str, heading: str) -> str:
    """The first ```python block under ``heading``."""
    section = markdown.split(f"## {heading}\n", 1)[1]
    return section.split("```python\n", 1)[1].split("```", 1)[0]


def test_the_readme_driver_in_ten_lines_runs(fmu_dir, tmp_path):
    code = code_block((ROOT / "README.md").read_text(), "The driver in ten lines")
    assert len(code.strip().splitlines()) <= 10
    assert code == code_block((ROOT / "docs" / "usage.md").read_text(), "The driver in ten lines")
    # its relative paths: build/ (the session's FMUs) and examples/ (the reference scenario)
    shutil.copytree(fmu_dir, tmp_path / "build")
    shutil.copytree(ROOT / "examples", tmp_path / "examples")
    proc = subprocess.run(
        [sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, timeout=300
    )
    assert proc.returncode == 0, proc.stderr
    printed = float(proc.stdout.split()[-1])
    rows = read_csv(str(tmp_path / "run.csv"))
    assert rows.dtype.names == ("time", "attitude.wz", "attitude.HX", "torque.MX")
    csv_rel = 1e-12  # 1: the CSV's decimal digits
    assert len(rows) == 6001 and rows["time"][0] == 0.0
    assert rows["time"][-1] == pytest.approx(600.0, rel=csv_rel)
    assert rows["attitude.wz"][0] == pytest.approx(3.56, rel=csv_rel)  # the start row: its start value
    assert printed == pytest.approx(rows["attitude.wz"][-1], rel=csv_rel)  # it printed the last row
    # the charge it set reached the torque unit: the torque is not the Q = 0 one (zero)
    assert np.abs(rows["torque.MX"]).max() > 0.0
    assert not (tmp_path / "build" / "native").exists()  # the ten lines ran the Python units
