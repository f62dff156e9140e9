import math

import pytest

from hydrasim.units import UnitError, to_si


@pytest.mark.parametrize("text,unit,expected", [
    ("120 mm", "m", 0.12),
    ("34.3 MPa", "Pa", 34.3e6),
    ("200 bar", "Pa", 20e6),
    ("210 L/min", "m^3/s", 210e-3 / 60),
    ("1800 rpm", "rad/s", 1800 * 2 * math.pi / 60),
    ("100 cm^3/rev", "m^3/rad", 100e-6 / (2 * math.pi)),
    ("2e-12", "m^3/s/Pa", 2e-12),          # YAML 1.1 reads this as text
    (5, "Pa", 5.0),
    ("10 ms", "s", 0.01),
    ("90 deg", "rad", math.pi / 2),
])
def test_quantities_convert_to_si(text, unit, expected):
    assert to_si(text, unit) == pytest.approx(expected, rel=1e-12)


def test_wrong_dimension_names_both():
    with pytest.raises(UnitError) as e:
        to_si("34.3 MPa", "m")
    assert "pressure" in str(e.value) and "m" in str(e.value)


def test_unknown_unit_and_nan_and_bool():
    for bad in ("12 foo", float("nan"), True, [1, 2]):
        with pytest.raises(UnitError):
            to_si(bad, "m")


def test_any_unit_goes_to_base_units():
    assert to_si("5 MPa", "any") == 5e6
    assert to_si("20 mm", "any") == pytest.approx(0.02)
