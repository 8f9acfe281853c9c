"""Sweep and trace files: self-describing HDF5 plus ``summary.csv``.

``sweep.h5`` (root attributes: every spec and model parameter, units,
backend, classifier, software version)::

    omega_ratio, rms_dte_bar, min_dte_bar, max_dte_bar,
    separation_fraction, backside_fraction   (n,) float64, attribute ``units``
    period                                   (n,) int64 (0: none)
    regime                                   (n,) UTF-8 strings
    poincare                                 (n, record, 4), attribute ``columns``/``units``
    state                                    (n,) variable-length uint8 (backend state after the point)

``summary.csv``: exactly the columns of :data:`SUMMARY_COLUMNS`, one row per
point in sweep order; beside it ``axis.json`` gives the ``omega_n`` [rad/s] of
the ``omega_m / omega_n`` column (also the root attribute ``omega_n`` of
``sweep.h5``). All are written to a temporary name and moved into place
(:func:`os.replace`).
"""
from __future__ import annotations

import csv
import io
import json
import os
from pathlib import Path

import h5py
import numpy as np

from .sweep import POINCARE_COLUMNS, POINCARE_UNITS, PointResult, SweepResult, SweepSpec

SUMMARY_COLUMNS = ("omega_ratio", "rms_dte_bar", "min_dte_bar", "max_dte_bar", "period", "regime",
                   "separation_fraction", "backside_fraction")
UNITS = {"omega_ratio": "1 (omega_m / omega_n, omega_n: the root attribute omega_n [rad/s])",
         "rms_dte_bar": "1 (lambda / b)", "min_dte_bar": "1 (lambda / b)", "max_dte_bar": "1 (lambda / b)",
         "period": "mesh periods (n of nT; 0 when not periodic)", "regime": "",
         "separation_fraction": "1 (fraction of recorded time)", "backside_fraction": "1 (fraction of recorded time)"}
SWEEP_FILE, SUMMARY_FILE, AXIS_FILE = "sweep.h5", "summary.csv", "axis.json"
OMEGA_N_NOTE = ("normalising frequency of omega_m/omega_n [rad/s]: the paper's omega_n(T_m) = sqrt(K0(T_m)/m_eq)"
                " (Eq. 15, sbg_fmu.parameters.normalising_frequency) unless overridden (model.omega_n)")


def _version() -> str:
    try:
        from importlib.metadata import version
        return version("sbg-fmu")
    except Exception:  # noqa: BLE001 - not installed: no version to record
        return "unknown"


def _replace_into(tmp: Path, path: Path) -> None:
    os.replace(tmp, path)


def write_summary(result: SweepResult, path: Path) -> Path:
    """``summary.csv`` of a sweep (columns :data:`SUMMARY_COLUMNS`)."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(SUMMARY_COLUMNS)
    for p in result.points:
        w.writerow([repr(getattr(p, c)) if isinstance(getattr(p, c), float) else getattr(p, c)
                    for c in SUMMARY_COLUMNS])
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    tmp.write_text(buf.getvalue())
    _replace_into(tmp, path)
    return path


def write_axis(result: SweepResult, path: Path) -> Path:
    """``axis.json``: the ``omega_n`` [rad/s] of a sweep's ``omega_m / omega_n`` axis."""
    doc = {"omega_n": result.omega_n, "omega_n_units": "rad/s", "torque": result.spec.model.torque,
           "torque_units": "N.m", "note": OMEGA_N_NOTE}
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    tmp.write_text(json.dumps(doc, indent=1) + "\n")
    _replace_into(tmp, path)
    return path


def _spec_attributes(spec: SweepSpec) -> dict:
    attrs = {}
    for k, v in spec.as_dict().items():
        if k == "model":
            for mk, mv in v.items():
                attrs[f"model.{mk}"] = "default (data set)" if mv is None else mv
        else:
            attrs[k] = v
    attrs["spec_json"] = json.dumps(spec.as_dict())
    return attrs


def write_sweep(result: SweepResult, folder) -> tuple[Path, Path]:
    """Write ``sweep.h5`` and ``summary.csv`` into ``folder``; return their paths."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / SWEEP_FILE
    tmp = folder / f".{SWEEP_FILE}.{os.getpid()}.tmp"
    with h5py.File(tmp, "w") as f:
        f.attrs.update(_spec_attributes(result.spec))
        f.attrs.update(omega_n=result.omega_n, omega_n_units="rad/s", omega_n_note=OMEGA_N_NOTE)
        f.attrs.update(backend=result.backend, classifier=result.classifier, software=f"sbg-fmu {_version()}",
                       transient_units="mesh periods", record_units="mesh periods",
                       model_torque_units="N.m (pinion torque T_m; average MS evaluated at it)",
                       model_half_backlash_units="m", model_damping_ratio_units="1",
                       model_inertia_units="kg.m2", poincare_section="once per mesh period, fixed mesh phase")
        for c in SUMMARY_COLUMNS:
            values = result.column(c)
            if c == "regime":
                ds = f.create_dataset(c, data=np.array(values, dtype=object), dtype=h5py.string_dtype())
            else:
                ds = f.create_dataset(c, data=values.astype(np.int64 if c == "period" else np.float64))
            ds.attrs["units"] = UNITS[c]
        pc = f.create_dataset("poincare", data=np.stack([p.poincare for p in result.points]), compression="gzip")
        pc.attrs["columns"] = list(POINCARE_COLUMNS)
        pc.attrs["units"] = list(POINCARE_UNITS)
        st = f.create_dataset("state", (len(result.points),), dtype=h5py.vlen_dtype(np.uint8))
        for i, p in enumerate(result.points):
            st[i] = np.frombuffer(p.state, dtype=np.uint8)
        st.attrs["description"] = f"serialised {result.backend} backend state after each point"
    _replace_into(tmp, path)
    write_axis(result, folder / AXIS_FILE)
    return path, write_summary(result, folder / SUMMARY_FILE)


def read_sweep(folder_or_file) -> SweepResult:
    """Read a sweep written by :func:`write_sweep`."""
    path = Path(folder_or_file)
    if path.is_dir():
        path = path / SWEEP_FILE
    with h5py.File(path, "r") as f:
        spec = SweepSpec.from_dict(json.loads(f.attrs["spec_json"]))
        cols = {c: f[c][()] for c in SUMMARY_COLUMNS}
        poincare, states = f["poincare"][()], f["state"][()]
        backend, clf = str(f.attrs["backend"]), str(f.attrs["classifier"])
        omega_n = float(f.attrs.get("omega_n", np.nan))
    regimes = [r.decode() if isinstance(r, bytes) else str(r) for r in cols["regime"]]
    points = tuple(PointResult(float(cols["omega_ratio"][i]), float(cols["rms_dte_bar"][i]),
                               float(cols["min_dte_bar"][i]), float(cols["max_dte_bar"][i]),
                               int(cols["period"][i]), regimes[i], float(cols["separation_fraction"][i]),
                               float(cols["backside_fraction"][i]), poincare[i], bytes(states[i]))
                   for i in range(len(regimes)))
    return SweepResult(spec, points, backend, clf, omega_n)


def write_trace(trace: dict, path, attrs: dict) -> Path:
    """Trace HDF5: 1-D datasets (``dte_bar`` ...), attributes ``dt`` [s], ``samples_per_mesh_period``
    and ``omega_n`` [rad/s] (the normalising frequency of its ``omega_ratio``)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    units = {"t": "s", "dte_bar": "1", "dte_bar_rate": "1", "dmt": "N.m", "contact": "1", "mesh_phase": "rad"}
    with h5py.File(tmp, "w") as f:
        for k, v in trace.items():
            f.create_dataset(k, data=np.asarray(v)).attrs["units"] = units.get(k, "")
        f.attrs.update({k: v for k, v in attrs.items() if v is not None})
    _replace_into(tmp, path)
    return path
