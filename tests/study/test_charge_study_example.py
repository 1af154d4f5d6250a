"""examples/charge_study.py, small and serial: it runs, its figure is written, and the drift
it reports is the torque's (proportional to Q while small; changed by the inclination)."""

import importlib.util
from pathlib import Path

import pytest

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "charge_study.py"


def test_charge_study_example(fmu_dir, tmp_path):
    spec = importlib.util.spec_from_file_location("charge_study", EXAMPLE)
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    rows_q, rows_inc = example.charge_study(
        stop=20.0, step=1.0, charges="1e-2,1", inclinations_deg=(0.0, 90.0), executor="serial",
        out_dir=tmp_path, build_dir=fmu_dir,
    )  # fmt: skip
    assert [r["status"] for r in rows_q + rows_inc] == ["ok"] * 8
    for model in (1, 2):
        drift = {r["torque.Q"]: r["drift_deg"] for r in rows_q if r["torque.torque_model"] == model}
        assert drift[1.0] / drift[1e-2] == pytest.approx(100.0, rel=1e-3)  # linear in Q over 20 s
        by_inc = [r["drift_deg"] for r in rows_inc if r["torque.torque_model"] == model]
        assert by_inc[0] != pytest.approx(by_inc[1], rel=0.01)  # the orbit plane matters
    assert (tmp_path / "charge_study_Q.csv").is_file() and (tmp_path / "charge_study_inc.csv").is_file()
    png = example.plot(rows_q, rows_inc, tmp_path / "c.png")
    assert png.stat().st_size > 20_000
