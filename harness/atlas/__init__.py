"""Regime atlas of the gear pair over speed x torque (or backlash, or damping): ``sbg atlas``.

``run_atlas(grid, options)`` returns an :class:`xarray.Dataset`; see ``docs/atlas.md``.
"""
from .grid import AtlasGrid, AtlasOptions, Axis
from .run import run_atlas

__all__ = ["AtlasGrid", "AtlasOptions", "Axis", "run_atlas"]
