"""Per-point checkpoints of a sweep, written atomically.

Layout of a checkpoint folder::

    spec.json           the sweep's spec (a resume must match it exactly)
    point_00000.npz     one file per finished point: its results, Poincaré
    point_00001.npz     samples and the backend state after it
    ...

Each file is written to a temporary name and moved into place with
:func:`os.replace`, so a sweep killed at any instant leaves only whole files;
resuming reloads the consecutive points from 0 and restores the state of the
last one. Cost per point is one small file, independent of the sweep length.
"""
from __future__ import annotations

import io
import json
import os
from pathlib import Path

import numpy as np

from .sweep import PointResult, SweepSpec

_SCALARS = ("omega_ratio", "rms_dte_bar", "min_dte_bar", "max_dte_bar", "period",
            "separation_fraction", "backside_fraction")


def atomic_write_bytes(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` via a temporary file and :func:`os.replace`."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    with open(tmp, "wb") as fh:
        fh.write(data)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)


class Checkpoint:
    """A sweep's checkpoint folder (see the module docstring)."""

    def __init__(self, folder):
        self.folder = Path(folder)

    def _point_path(self, index: int) -> Path:
        return self.folder / f"point_{index:05d}.npz"

    def load(self, spec: SweepSpec) -> list[PointResult]:
        """Finished points of ``spec`` (empty when there is no checkpoint)."""
        spec_file = self.folder / "spec.json"
        if not spec_file.exists():
            return []
        saved = json.loads(spec_file.read_text())
        if saved != json.loads(json.dumps(spec.as_dict())):
            raise ValueError(f"checkpoint {self.folder} belongs to another sweep spec: {saved}")
        points, i = [], 0
        while self._point_path(i).exists():
            with np.load(self._point_path(i), allow_pickle=False) as z:
                points.append(PointResult(
                    float(z["omega_ratio"]), float(z["rms_dte_bar"]), float(z["min_dte_bar"]),
                    float(z["max_dte_bar"]), int(z["period"]), str(z["regime"]),
                    float(z["separation_fraction"]), float(z["backside_fraction"]),
                    z["poincare"].copy(), z["state"].tobytes()))
            i += 1
        return points

    def save(self, spec: SweepSpec, points: list[PointResult]) -> None:
        """Record the last of ``points`` (and the spec on the first call)."""
        self.folder.mkdir(parents=True, exist_ok=True)
        spec_file = self.folder / "spec.json"
        if not spec_file.exists():
            atomic_write_bytes(spec_file, json.dumps(spec.as_dict(), indent=1).encode())
        p = points[-1]
        buf = io.BytesIO()
        np.savez(buf, **{k: getattr(p, k) for k in _SCALARS}, regime=np.array(p.regime),
                 poincare=p.poincare, state=np.frombuffer(p.state, dtype=np.uint8))
        atomic_write_bytes(self._point_path(len(points) - 1), buf.getvalue())
