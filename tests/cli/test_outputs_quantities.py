"""lorentz_fmu.quantities: numbers with units, against conversions written out by hand."""

import math

import pytest
from lorentz_fmu.quantities import accepted_units, parse_interval, split_quantity, to_declared

DEG = {"deg": (180.0 / math.pi, 0.0)}  # what the modelDescription declares for rad


@pytest.mark.parametrize(
    ("text", "want"),
    [
        ("25 deg", (25.0, "deg")),
        ("25deg", (25.0, "deg")),
        (" -0.5 rad ", (-0.5, "rad")),
        ("1e-6 C", (1e-6, "C")),
        ("8.5 kg.m2", (8.5, "kg.m2")),
        (".5", (0.5, "")),
        ("3.56 rad/s", (3.56, "rad/s")),
    ],
)
def test_split(text, want):
    assert split_quantity(text) == want


@pytest.mark.parametrize("text", ["abc", "25 deg extra", "deg 25", "", "1..2 m", "25 +m"])
def test_not_a_quantity(text):
    assert split_quantity(text) is None


def test_conversions_into_the_declared_unit():
    assert to_declared("inc", "25 deg", "rad", DEG) == pytest.approx(25 * math.pi / 180, rel=1e-15)
    assert to_declared("inc", "0.1 rad", "rad", DEG) == 0.1
    assert to_declared("inc", "0.1", "rad", DEG) == 0.1  # a bare number: the declared unit
    assert to_declared("a", "750 km", "m") == 750e3
    assert to_declared("wz_0", "34 rpm", "rad/s") == pytest.approx(34 * 2 * math.pi / 60, rel=1e-15)
    assert to_declared("t", "1.5 h", "s") == 5400.0
    assert to_declared("t", "2 d", "s") == 172800.0
    # a display unit with an offset (FMI 2.0: display = factor * value + offset), e.g. degC
    assert to_declared("T", "25 degC", "K", {"degC": (1.0, -273.15)}) == pytest.approx(298.15, rel=1e-15)
    assert list(accepted_units("rad/s", {"deg/s": (57.3, 0.0)})) == ["rad/s", "deg/s", "rpm"]


@pytest.mark.parametrize(
    ("args", "text"),
    [
        (
            ("inc", "25 m", "rad", DEG),
            "inc = '25 m': 'm' is not a unit of this variable (declared in rad; units: rad, deg)",
        ),
        (("Q", "1 deg", "C"), "Q = '1 deg': 'deg' is not a unit of this variable (declared in C; units: C)"),
        (("inc", "twenty", "rad", DEG), "inc = 'twenty' must be a number (or a number and a unit: rad, deg)"),
    ],
)
def test_wrong_units_name_key_value_and_units(args, text):
    with pytest.raises(ValueError) as exc:
        to_declared(*args)
    assert str(exc.value) == text


@pytest.mark.parametrize(
    ("value", "want"),
    [
        (60, (60.0, "s")),
        ("60 s", (60.0, "s")),
        ("10min", (600.0, "s")),
        ("1 d", (86400.0, "s")),
        ("100 steps", (100.0, "steps")),
        ("1 step", (1.0, "steps")),
    ],
)
def test_intervals(value, want):
    assert parse_interval("i", value) == want
