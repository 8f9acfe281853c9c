"""sbg_fmu: spiral-bevel-gear torsional mesh dynamics (Molaie, Zippo, Pellicano 2025) and its FMU."""
from .model import Model, SolverError, StepStatistics
from .parameters import ModelConfig

__all__ = ["Model", "ModelConfig", "SolverError", "StepStatistics"]
__version__ = "0.1.0"
