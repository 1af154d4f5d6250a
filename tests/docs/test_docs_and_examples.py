"""The docs tell the truth: the variable tables of docs/variables.md match the units, and the
examples they show run."""

import re
import sys
from pathlib import Path

import numpy as np
from lorentz_fmu.fmi import charge_controller, environment_torques, lorentz_torque, rigid_body_attitude

ROOT = Path(__file__).resolve().parents[2]
VARIABLES_DOC = (ROOT / "docs" / "variables.md").read_text()


def table_rows(title: str) -> dict[str, tuple[str, str]]:
    """name -> (causality, unit) from the table under '### title' in docs/variables.md."""
    lines = VARIABLES_DOC.split(f"### {title}\n", 1)[1].strip().splitlines()
    table = [ln for ln in lines[: next(i for i, ln in enumerate(lines) if not ln.startswith("|"))]]
    rows = {}
    for line in table[2:]:
        cells = [c.strip() for c in line.strip("|").split("|")]
        for name in re.findall(r"`([^`]+)`", cells[0]):
            rows[name] = (cells[1], cells[2])
    return rows


def test_the_environment_table_of_the_docs_matches_the_unit():
    rows = table_rows("EnvironmentTorques")
    variables = environment_torques.VARIABLES
    assert set(rows) == {v.name for v in variables}
    shared = {v.name: v for v in lorentz_torque.VARIABLES}
    for v in variables:
        causality, unit = rows[v.name]
        assert causality == v.causality, v.name
        # the rows that say "as LorentzTorque" must be LorentzTorque's own declaration
        assert unit == (v.unit or v.type) or (unit == "as LorentzTorque" and shared.get(v.name) == v), v.name


def test_variable_tables_of_the_docs_match_the_units():
    units = [
        ("LorentzTorque", lorentz_torque),
        ("RigidBodyAttitude", rigid_body_attitude),
        ("ChargeController", charge_controller),
    ]
    for title, module in units:
        rows = table_rows(title)
        assert set(rows) == {v.name for v in module.VARIABLES}, title
        for v in module.VARIABLES:
            assert rows[v.name] == (v.causality, v.unit or v.type), v.name


def test_fmpy_example_runs(torque_fmu):
    sys.path.insert(0, str(ROOT / "examples"))
    try:
        from fmpy_torque import torque_over_an_orbit
    finally:
        sys.path.pop(0)
    res = torque_over_an_orbit(str(torque_fmu))
    assert res.dtype.names[0] == "time" and len(res) == 600
    assert np.isfinite(res["Mz"]).all() and np.abs(res["Mz"]).max() > 0
    # |B| of a dipole at 750 km lies between B0/r³ and 2 B0/r³ (equator to pole)
    scale = 7.943e15 / res["r"] ** 3
    assert np.all((res["B"] >= scale * 0.999) & (res["B"] <= 2 * scale))
