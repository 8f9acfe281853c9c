"""Completion of pythonfmu's modelDescription.xml for the companion FMUs.

The completion is the shared :func:`fmu_build.model_description.complete`
(units on every Real, exact start values, Outputs without direct feedthrough,
InitialUnknowns, capability flags) with each companion's table and the unit
definitions below, which extend :data:`fmu_build.model_description.UNITS`.
"""
from __future__ import annotations

from fmu_build import model_description as shared
from fmu_build.model_description import UNITS as GEAR_UNITS

UNITS = {
    **GEAR_UNITS,
    "s": ({"s": 1}, 1.0),
    "J": ({"kg": 1, "m": 2, "s": -2}, 1.0),
    "W": ({"kg": 1, "m": 2, "s": -3}, 1.0),
    "rad/s2": ({"rad": 1, "s": -2}, 1.0),
    "N.m/rad": ({"kg": 1, "m": 2, "s": -2, "rad": -1}, 1.0),
    "N.m.s/rad": ({"kg": 1, "m": 2, "s": -1, "rad": -1}, 1.0),
    "N.m.s2/rad2": ({"kg": 1, "m": 2, "rad": -2}, 1.0),
}
"""Unit name -> (SI base-unit exponents, factor)."""


def complete(xml: bytes, table) -> bytes:
    """The completed model description of a companion FMU (the shared completion, these units)."""
    return shared.complete(xml, table, UNITS)
