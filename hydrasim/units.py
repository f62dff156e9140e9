"""Quantities with units -> SI floats, via pint.

``to_si("120 mm", "m") == 0.12``; a bare number is taken as already SI.
Angles are in radians, so ``rpm`` becomes rad/s and ``cm^3/rev`` becomes
m^3/rad: a pump's ``Q = D * omega`` holds in SI without 2*pi factors.
"""
from __future__ import annotations

import functools
import math

import pint

try:  # a parsed-definitions cache makes the registry 5x faster to build
    ureg = pint.UnitRegistry(cache_folder=":auto:")
except Exception:  # read-only home or an older pint
    ureg = pint.UnitRegistry()
ureg.define("rev = revolution")  # "cm^3/rev" as engineers write it


class UnitError(ValueError):
    """A value whose unit cannot be read or has the wrong dimension."""


@functools.lru_cache(maxsize=None)
def _unit(unit: str):
    return ureg.Quantity(1.0, unit if unit not in ("1", "-", "") else "dimensionless")


def to_si(value, unit: str) -> float:
    """Convert ``value`` (number or string like ``"34.3 MPa"``) to a float in the SI
    unit ``unit`` (e.g. ``"Pa"``, ``"m^3/s"``, ``"1"``). Raises UnitError."""
    if isinstance(value, bool):
        raise UnitError(f"expected a number in {describe(unit)}, got {value!r}")
    if unit == "any":
        return _to_base(value)
    if isinstance(value, (int, float)):
        v = float(value)
        if math.isnan(v):
            raise UnitError(f"expected a number, got {value!r}")
        return v
    if not isinstance(value, str):
        raise UnitError(f"expected a number or a quantity like '12 mm', got {type(value).__name__} {value!r}")
    text = value.strip()
    try:  # YAML 1.1 reads "2e-12" as text: a bare number is SI, as for numbers
        return to_si(float(text), unit)
    except ValueError:
        pass
    try:
        q = ureg.Quantity(text)
    except Exception as exc:  # pint raises several types
        raise UnitError(f"cannot read {value!r} as a quantity ({exc.__class__.__name__}: {exc})") from None
    target = _unit(unit)
    if not isinstance(q, pint.Quantity):
        q = ureg.Quantity(float(q), "dimensionless")
    try:
        v = q.to(target.units).magnitude
    except pint.DimensionalityError:
        raise UnitError(
            f"{value!r} is {_dimname(q)}, but {describe(unit)} was expected") from None
    v = float(v)
    if math.isnan(v):
        raise UnitError(f"expected a number, got {value!r}")
    return v


def _to_base(value) -> float:
    """A signal value of any dimension to SI base units."""
    if isinstance(value, (int, float)):
        v = float(value)
    elif isinstance(value, str):
        try:
            q = ureg.Quantity(value.strip())
        except Exception as exc:
            raise UnitError(f"cannot read {value!r} as a quantity ({exc})") from None
        v = float(q.to_base_units().magnitude) if isinstance(q, pint.Quantity) else float(q)
    else:
        raise UnitError(f"expected a number or a quantity like '12 mm', got {value!r}")
    if math.isnan(v):
        raise UnitError(f"expected a number, got {value!r}")
    return v


_DIMENSIONS = {
    "[mass] / [length] / [time] ** 2": "a pressure",
    "[length]": "a length", "[length] ** 3": "a volume", "[length] ** 2": "an area",
    "[length] ** 3 / [time]": "a flow", "[time]": "a time", "[mass]": "a mass",
    "[length] / [time]": "a velocity", "[mass] * [length] / [time] ** 2": "a force",
    "1 / [time]": "a frequency or rate", "dimensionless": "a pure number",
}


def _dimname(q) -> str:
    d = str(q.dimensionality)
    return _DIMENSIONS.get(d, d)


def describe(unit: str) -> str:
    """'a value in Pa (e.g. \"20 MPa\")' style text for error messages."""
    examples = {
        "Pa": "'34.3 MPa' or '200 bar'", "m": "'120 mm'", "m^3": "'2 L'",
        "m^3/s": "'210 L/min'", "m^3/rad": "'100 cm^3/rev'", "rad/s": "'1800 rpm'",
        "s": "'10 ms'", "kg": "'100 kg'", "N": "'10 kN'", "1": "a plain number",
        "m^2": "'50 mm^2'", "Hz": "'20 Hz'",
    }
    ex = examples.get(unit)
    u = "a pure number" if unit in ("1", "-", "") else f"a value in {unit}"
    return f"{u} (e.g. {ex})" if ex and unit not in ("1", "-", "") else u
