"""Each example is a function; these run them small, with plotting off, and check what
they are meant to show."""

import numpy as np
import pytest


def test_reference_spinner_with_a_realistic_charge_changes_nothing_measurable(examples, fmu_dir):
    res = examples.reference_spinner.run_reference_spinner(stop=60.0, build_dir=fmu_dir)
    assert len(res) == 601 and res.dtype.names[0] == "time"
    H = np.column_stack([res[f"attitude.H{c}"] for c in "XYZ"])
    assert np.linalg.norm(H[-1] - H[0]) / np.linalg.norm(H[0]) < 1e-9  # Q = 1e-6 C
    assert np.abs(res["torque.Mx"]).max() < 1e-9  # N.m: ~1e-11, as MODEL.md says


def test_report_torque_is_about_eight_times_the_centred_charge_moment_torque(examples, fmu_dir):
    # Structure (MODEL.md): S = (Q B0/r³) diag(d², d², h²) against J = Q diag(d²/8, d²/8, h²/12):
    # for a spin about the shell's axis the transverse terms dominate, a factor near 8.
    table = examples.torque_models.compare_torque_models(stop=30.0, build_dir=fmu_dir)
    ratio = table["report (50)-(52)"]["rms_torque"] / table["charge-moment, centred"]["rms_torque"]
    assert 6.0 < ratio < 12.0
    # An offset of the charge centre brings in Q ρ_q × (V × B): far larger (MODEL.md, Peck 2005).
    offset = table["charge-moment, 1 cm offset in x"]["rms_torque"]
    assert offset > 10 * table["charge-moment, centred"]["rms_torque"]


def test_charge_sweep_is_linear_and_a_realistic_charge_does_nothing(examples, fmu_dir):
    table = examples.charge_sweep.sweep_charge(charges=(1e-6, 1e-2, 1.0), stop=300.0, build_dir=fmu_dir)
    drift = dict(zip(table["Q"], table["drift_deg"], strict=True))
    assert drift[1.0] / drift[1e-2] == pytest.approx(100.0, rel=0.01)
    assert drift[1e-6] < 1e-6  # deg over 300 s
    assert examples.charge_sweep.charge_for_drift(table) > 1.0  # C for 1 deg per 300 s


def test_convergence_example_runs_and_plots(examples, fmu_dir, tmp_path):
    study = examples.convergence.convergence_study(steps=(0.2, 0.1), stop=30.0, build_dir=fmu_dir)
    examples.convergence.plot_study(study, str(tmp_path / "c.png"))
    assert (tmp_path / "c.png").stat().st_size > 10_000
    assert all(len(row["errors"]) == 2 for row in study.values())
