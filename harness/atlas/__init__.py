"""Regime atlas of the gear pair over speed x torque (or backlash, or damping): ``sbg atlas``.

``run_atlas(grid, options)`` returns an :class:`xarray.Dataset`; see ``docs/atlas.md``.
xarray (the ``harness`` extra) is imported only when :func:`run_atlas` is first looked up,
so that ``sbg`` (which registers ``sbg.atlas``) runs without the extras.
"""
from .grid import AtlasGrid, AtlasOptions, Axis

__all__ = ["AtlasGrid", "AtlasOptions", "Axis", "run_atlas"]


def __getattr__(name: str):
    if name == "run_atlas":
        from .run import run_atlas
        return run_atlas
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
