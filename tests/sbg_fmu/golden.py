"""Golden regression set of the gear model: steady states at documented points, from a 4x run.

Each point is defined in physical units -- pinion speed ``n_s`` [rpm], pinion
torque ``T_m`` [N m], half backlash ``b`` [m], damping ratio ``xi`` [-] -- so
that it does not move when a normalisation (``omega_n``) changes. From static
equilibrium at the point the model runs ``transient`` mesh periods and records
``record`` Poincaré points (one per mesh period, ``(lambda/b, lambda_bar')``),
the RMS, minimum and maximum of ``DTE_bar`` and the separation and backside
fractions over the recorded periods (``sbg_fmu.simulate.run_at_speed``).

The stored values come from a run at ``GOLDEN_SCALE`` times the default
resolution (both ``steps_per_mesh_period`` and ``steps_per_contact_period``);
``tests/sbg_fmu/test_golden.py`` compares the default resolution against them
within the model's convergence standard (``TOLERANCE``, 1e-6 b), so that any
change of the physics or of the numerics shows up as a diff someone decides on.

Regenerate only with ``make golden`` (``python tests/sbg_fmu/golden.py --write``); a
commit that does so must say why the values changed.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from sbg_fmu.model import Model
from sbg_fmu.parameters import ModelConfig
from sbg_fmu.simulate import SpeedRun, run_at_speed

GOLDEN_FILE = Path(__file__).resolve().parents[1] / "data" / "golden" / "gear_model.json"
GOLDEN_SCALE = 4
"""Resolution of the stored run, as a multiple of the default resolution."""
TOLERANCE = 1e-6
"""Convergence standard: default vs 4x resolution, in units of b (Poincaré points, RMS,
extremes) and of the period (fractions)."""
COMMAND = "make golden  (python tests/sbg_fmu/golden.py --write)"


@dataclass(frozen=True)
class GoldenPoint:
    """One documented operating point (physical units).

    Attributes
    ----------
    name : str
        Identifier.
    regime : {"contact", "separation", "backside"}
        The contact regime of the recorded motion (checked when writing).
    data_set, stiffness_model : str
        ``ModelConfig`` fields.
    n_s : float
        Pinion speed [rpm].
    T_m : float
        Pinion torque [N m] (also the average-MS reference torque).
    half_backlash : float
        b [m].
    damping_ratio : float
        xi [-].
    transient, record : int
        Mesh periods integrated before and during recording.
    gte_mean : str, optional
        ``ModelConfig.gte_mean``; ``None`` takes the data set's option.
    check_scale : int
        Resolution the test compares at: 1 (the default) where the default
        resolution meets ``TOLERANCE``; ``GOLDEN_SCALE`` where it does not (these
        backside and separation points then detect any change of the physics,
        and ``default_resolution_difference`` in the file records how far the
        default resolution is from the converged value).
    """

    name: str
    regime: str
    data_set: str
    stiffness_model: str
    n_s: float
    T_m: float
    half_backlash: float
    damping_ratio: float
    transient: int = 1500
    record: int = 8
    check_scale: int = 1
    gte_mean: str | None = None


_P, _R = "paper_tables_gte", "paper_study_gte"
POINTS = (
    GoldenPoint("paper-adaptive-nominal-contact", "contact", _P, "adaptive", 36000.0, 179.04, 50e-6, 0.02),
    GoldenPoint("paper-adaptive-low-contact", "contact", _P, "adaptive", 42000.0, 89.5, 25e-6, 0.02),
    GoldenPoint("paper-average-nominal-contact", "contact", _P, "average", 42000.0, 179.04, 50e-6, 0.02),
    GoldenPoint("paper-average-nominal-separation", "separation", _P, "average", 30000.0, 179.04, 50e-6, 0.02),
    GoldenPoint("paper-average-low-separation", "separation", _P, "average", 30000.0, 89.5, 25e-6, 0.02),
    GoldenPoint("reversed-adaptive-nominal-contact", "contact", _R, "adaptive", 42000.0, 179.04, 50e-6, 0.02, gte_mean="removed"),
    GoldenPoint("reversed-average-low-contact", "contact", _R, "average", 42000.0, 89.5, 25e-6, 0.02, gte_mean="removed"),
    GoldenPoint("reversed-average-low-separation", "separation", _R, "average", 30000.0, 89.5, 25e-6, 0.02, gte_mean="removed"),
    GoldenPoint("reversed-average-nominal-separation", "separation", _R, "average", 30000.0, 179.04, 50e-6, 0.02,
                check_scale=GOLDEN_SCALE, gte_mean="removed"),
    GoldenPoint("reversed-adaptive-low-backside", "backside", _R, "adaptive", 25000.0, 89.5, 25e-6, 0.02,
                check_scale=GOLDEN_SCALE, gte_mean="removed"),
    GoldenPoint("reversed-average-low-backside", "backside", _R, "average", 25000.0, 89.5, 25e-6, 0.02,
                check_scale=GOLDEN_SCALE, gte_mean="removed"),
    GoldenPoint("reversed-adaptive-low-backside-damped", "backside", _R, "adaptive", 25000.0, 89.5, 50e-6, 0.05,
                check_scale=GOLDEN_SCALE, gte_mean="removed"),
    GoldenPoint("reversed-kept-adaptive-low-backside", "backside", _R, "adaptive", 22000.0, 89.5, 50e-6, 0.02,
                check_scale=GOLDEN_SCALE),
)
"""Periodic steady states (periods 1, 2 and 4) reached from static equilibrium. Data set ``paper_tables_gte``
shows no backside contact from static equilibrium at these torques (scanned 7300-42000 rpm), so the
backside points are of ``paper_study_gte``; all but its last point pin its GTE mean to
"removed", the last takes the data set's own option (kept). At the points with ``check_scale = 4`` the
default resolution misses the 1e-6 b standard (measured 1.6e-6 to 3e-4 b, see the file)."""


def regime_of(run: SpeedRun) -> str:
    """``"backside"`` if any backside contact, else ``"separation"`` if any contact loss, else ``"contact"``."""
    if run.backside_fraction > 0.0:
        return "backside"
    return "separation" if run.separation_fraction > 0.0 else "contact"


def compute(point: GoldenPoint, scale: int = 1) -> SpeedRun:
    """Steady state at ``point`` with ``scale`` times the default resolution."""
    base = ModelConfig(data_set=point.data_set, stiffness_model=point.stiffness_model, reference_torque=point.T_m,
                       half_backlash=point.half_backlash, damping_ratio=point.damping_ratio, gte_mean=point.gte_mean)
    config = base.with_(steps_per_mesh_period=scale * base.steps_per_mesh_period,
                        steps_per_contact_period=scale * base.steps_per_contact_period)
    model = Model(config, speed=point.n_s, torque=point.T_m)
    return run_at_speed(model, model.gear.rpm_to_omega_ratio(point.n_s), transient=point.transient,
                        record=point.record)


def values(run: SpeedRun) -> dict:
    """The stored quantities of a run (plain JSON types)."""
    return {"poincare": run.poincare.tolist(), "rms_dte_bar": run.rms_dte_bar, "min_dte_bar": run.min_dte_bar,
            "max_dte_bar": run.max_dte_bar, "separation_fraction": run.separation_fraction,
            "backside_fraction": run.backside_fraction}


def differences(stored: dict, run: SpeedRun) -> dict:
    """Largest absolute difference of each stored quantity from ``run``."""
    new = values(run)
    return {key: float(np.max(np.abs(np.asarray(new[key]) - np.asarray(stored[key])))) for key in stored}


def _git_commit() -> str:
    try:
        out = subprocess.run(["git", "rev-parse", "HEAD"], cwd=GOLDEN_FILE.parent, capture_output=True,
                             text=True, check=True)
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=GOLDEN_FILE.parent,
                               capture_output=True, text=True, check=True).stdout.strip()
        return out.stdout.strip() + ("+uncommitted changes" if dirty else "")
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def write(path: Path = GOLDEN_FILE) -> dict:
    """Compute every point at ``GOLDEN_SCALE`` and write the set atomically; ValueError if a point
    is not in its documented regime or the default resolution misses it by more than ``TOLERANCE``."""
    points = []
    for point in POINTS:
        fine = compute(point, GOLDEN_SCALE)
        if regime_of(fine) != point.regime:
            raise ValueError(f"golden point {point.name!r} is in regime {regime_of(fine)!r}, documented"
                             f" {point.regime!r}")
        coarse = differences(values(fine), compute(point, 1))
        worst = max(coarse.values())
        if point.check_scale == 1 and worst > TOLERANCE:
            raise ValueError(f"golden point {point.name!r}: the default resolution differs from the"
                             f" {GOLDEN_SCALE}x run by {worst:.2e} > {TOLERANCE} (not converged, or not periodic)")
        points.append({"point": asdict(point), "values": values(fine), "default_resolution_difference": coarse})
    data = {"description": __doc__.splitlines()[0], "command": COMMAND, "git_commit": _git_commit(),
            "resolution": f"{GOLDEN_SCALE}x the default steps_per_mesh_period and steps_per_contact_period",
            "scale": GOLDEN_SCALE, "tolerance": TOLERANCE, "points": points}
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=".tmp")
    with os.fdopen(fd, "w") as f:
        json.dump(data, f, indent=1)
        f.write("\n")
    os.replace(tmp, path)
    return data


def load(path: Path = GOLDEN_FILE) -> dict:
    """The stored golden set."""
    return json.loads(Path(path).read_text())


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python tests/sbg_fmu/golden.py", description=__doc__.splitlines()[0])
    parser.add_argument("--write", action="store_true", help=f"recompute and write {GOLDEN_FILE.name}")
    args = parser.parse_args(argv)
    if args.write:
        data = write()
        print(f"wrote {len(data['points'])} points to {GOLDEN_FILE} (commit {data['git_commit']})")
        return 0
    worst = 0.0
    for entry in load()["points"]:
        point = GoldenPoint(**entry["point"])
        diff = differences(entry["values"], compute(point, point.check_scale))
        worst = max(worst, max(diff.values()))
        print(f"{point.name:36s} max |default - golden| = {max(diff.values()):.2e}")
    return 0 if worst <= TOLERANCE else 1


if __name__ == "__main__":
    sys.exit(main())
