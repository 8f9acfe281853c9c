"""The mesh data files of the native FMUs (``resources/<stiffness_model>-<gte_mean>.bin``).

One file per stiffness model and GTE-mean option of the data set the FMU is built for: the header
scalars and arrays of :mod:`fmu_build.native.layout`, as little-endian float64, taken from an
``sbg_fmu.Model`` of that configuration (its very arrays, so the native FMU evaluates the same numbers).
The C layer reads a file into memory as it is.
"""
from __future__ import annotations

import numpy as np

from sbg_fmu import fourier
from sbg_fmu.model import Model
from sbg_fmu.parameters import ModelConfig, omega_n_source
from sbg_fmu.phase_grid import MAX_SLOTS_PER_PERIOD, stage_fractions

from . import layout as L


def file_name(stiffness_model: str, gte_mean: str) -> str:
    """Name of the mesh data file of a stiffness model and GTE-mean option."""
    return f"{stiffness_model}-{gte_mean}.bin"


def gte_overlap(gte: np.ndarray) -> float:
    """Largest ``e^R - e^F`` over the mesh cycle [m] (``sbg_fmu.parameters.check_clearance``'s sampling)."""
    psi = np.linspace(0.0, 2.0 * np.pi, 721)
    return float(np.max(fourier.evaluate(gte[1], psi) - fourier.evaluate(gte[0], psi)))


def mesh_data(config: ModelConfig) -> np.ndarray:
    """The mesh data of ``config`` (its data set, stiffness model, GTE mean, pressure angle, reference
    torque; the other fields do not enter): the float64 vector of :mod:`fmu_build.native.layout`."""
    model = Model(config.with_(half_backlash=1.0))  # b does not enter the tables; a wide one passes any GTE overlap
    tables, method = model.kernel_arrays().tables, model.method
    k0, omega_n_fixed = omega_n_source(config, model.data, model.gear.reference_torque)
    header = np.zeros(L.D_HEADER)
    header[L.D_VERSION] = L.FORMAT_VERSION
    header[L.D_N_COEF], header[L.D_N_STAGES] = tables.gte.shape[1], method.stages
    header[L.D_FWD_ROWS], header[L.D_REV_ROWS] = tables.fwd.cells.shape[0], tables.rev.cells.shape[0]
    header[L.D_FWD_WIDTH], header[L.D_REV_WIDTH] = tables.fwd.width, tables.rev.width
    gear = model.gear
    header[L.D_TEETH], header[L.D_R_P], header[L.D_R_G], header[L.D_A] = gear.teeth_pinion, gear.r_p, gear.r_g, gear.a
    header[L.D_K0], header[L.D_OMEGA_N_FIXED], header[L.D_K_MAX] = k0, omega_n_fixed, model.mesh.k_max
    header[L.D_OVERLAP] = gte_overlap(tables.gte)
    if model.data.mesh_type == "tca":
        header[L.D_FWD_VALID] = model.data["forward_valid_torque"]
        header[L.D_REV_VALID] = model.data["reverse_valid_torque"]
    header[L.D_CAPACITY] = MAX_SLOTS_PER_PERIOD
    parts = (header, tables.gte, tables.gte_rate, tables.fwd.cells, tables.rev.cells, method.a, method.b,
             stage_fractions(method.a))
    return np.concatenate([np.ascontiguousarray(a, dtype="<f8").ravel() for a in parts])
