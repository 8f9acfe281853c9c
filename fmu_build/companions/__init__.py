"""Companion FMUs of the drivetrain co-simulation: motor, torsional shaft, load (see docs/drivetrain.md)."""
from .build import MODELS, build, build_all

__all__ = ["MODELS", "build", "build_all"]
