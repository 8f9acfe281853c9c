"""Loading and validation of gear-pair data sets.

A data set is a folder holding ``parameters.json`` and, for a mesh of type
``"tca"``, two CSV files of loaded tooth-contact-analysis polynomials (one row
per mesh step, Eq. (2)): the forward (drive flank) and reverse (coast flank)
curves. The paper's gear pair is the data set ``"paper_tables_gte"`` in this package's
``data/`` folder; another gear pair in the same format loads the same way, by
name (a folder under ``data/``) or by path. A mesh of type ``"analytic"`` needs
no CSV: it is the classical Kahraman-Singh SDOF mesh (constant or harmonic
stiffness, sinusoidal GTE), see :mod:`sbg_fmu.mesh`.

Every value in ``parameters.json`` is ``{"value", "unit", "source"}`` with the
source tagged ``"Table N"``, ``"derived: formula"`` or ``"assumed: reason"``.
An optional ``"options"`` section holds the data set's defaults of the
modelling options of :class:`sbg_fmu.ModelConfig` that are words, not numbers
(``damping_on``, ``gte_mean``), each ``{"value", "source"}`` with a tagged
source; a :class:`ModelConfig` field that is set overrides them.
Loading reports every problem at once (:class:`DataSetError`), each with file
and line.
"""
from __future__ import annotations

import json
import math
import warnings
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

DATA_ROOT = Path(str(resources.files(__package__) / "data"))
"""The bundled data sets: package data of ``sbg_fmu`` (``sbg_fmu/data``, in a wheel and in the
FMU's ``resources/sbg_fmu/data`` alike)."""

POLY_COLUMNS = ("step", "a1", "a2", "a3", "a4", "a5", "a6", "a7", "a8", "a9", "a10")
SOURCE_TAGS = ("Table", "Sec.", "derived:", "assumed:")
OPTIONS = {"damping_on": ("dte_rate", "relative_rate"), "gte_mean": ("removed", "kept")}
"""Word-valued options a data set may set, with their allowed values (defaults: the first)."""
REQUIRED_PARAMETERS = {
    "tca": ("teeth_pinion", "teeth_gear", "mean_radius_pinion", "mean_radius_gear",
            "pressure_angle", "spiral_angle", "inertia_pinion", "inertia_gear",
            "half_backlash", "damping_ratio", "nominal_torque",
            "forward_valid_torque", "reverse_valid_torque", "gte_sign"),
    "analytic": ("teeth_pinion", "teeth_gear", "mean_radius_pinion", "mean_radius_gear",
                 "pressure_angle", "spiral_angle", "inertia_pinion", "inertia_gear",
                 "half_backlash", "damping_ratio", "nominal_torque",
                 "mesh_stiffness", "stiffness_variation", "gte_amplitude",
                 "reverse_stiffness_ratio"),
}


class DataSetError(ValueError):
    """A data set failed validation; ``problems`` lists every problem found."""

    def __init__(self, problems: list[str]):
        self.problems = list(problems)
        super().__init__("invalid data set:\n  " + "\n  ".join(self.problems))


@dataclass(frozen=True)
class DataSet:
    """A validated gear-pair data set.

    Attributes
    ----------
    name : str
        Data-set name (folder name).
    mesh_type : str
        ``"tca"`` (polynomial force-deflection tables) or ``"analytic"``.
    values : dict[str, float]
        Parameter values in the units of ``units``.
    units, sources : dict[str, str]
        Unit and provenance of each value.
    options : dict[str, str]
        The data set's defaults of the word-valued options (:data:`OPTIONS`),
        each option present: the ``"options"`` section, else the first allowed value.
    option_sources : dict[str, str]
        Provenance of each option given in ``"options"``.
    forward, reverse : numpy.ndarray or None
        Shape ``(n_steps, 10)`` polynomial coefficients ``a1..a10`` of Eq. (2)
        (``x`` gear torque [N m] -> gear rotation [rad]), one mesh period
        sampled at ``n_steps`` distinct steps (the duplicated last step
        removed). ``None`` for an analytic mesh.
    """

    name: str
    mesh_type: str
    values: dict
    units: dict
    sources: dict
    forward: np.ndarray | None
    reverse: np.ndarray | None
    options: dict
    option_sources: dict

    def __getitem__(self, key: str) -> float:
        return self.values[key]


RENAMED = {"paper": "paper_tables_gte", "paper_gte_reversed": "paper_study_gte"}
"""Former names of bundled data sets (before 2026-12), still accepted with a DeprecationWarning."""


def resolve(data_set: str | Path) -> Path:
    """Folder of a data set given by name (under :data:`DATA_ROOT`) or path.

    A former name (:data:`RENAMED`) that is not a folder of its own resolves to the
    renamed data set, with a DeprecationWarning naming the new name.
    """
    name = str(data_set)
    if name in RENAMED and not Path(name).exists() and not (DATA_ROOT / name / "parameters.json").is_file():
        warnings.warn(f"data set {name!r} is now called {RENAMED[name]!r}; the old name will be removed",
                      DeprecationWarning, stacklevel=3)
        name = RENAMED[name]
    path = Path(name)
    if not path.is_absolute() and not path.exists():
        path = DATA_ROOT / name
    if not (path / "parameters.json").is_file():
        known = sorted(p.name for p in DATA_ROOT.iterdir() if (p / "parameters.json").is_file())
        raise DataSetError([f"unknown data set {str(data_set)!r}: no parameters.json in {path}"
                            f" (bundled data sets: {', '.join(known)})"])
    return path


def load(data_set: str | Path = "paper_tables_gte") -> DataSet:
    """Load and validate a data set; raise :class:`DataSetError` listing every problem."""
    folder = resolve(data_set)
    problems: list[str] = []
    meta = _read_json(folder / "parameters.json", problems)
    if meta is None:
        raise DataSetError(problems)
    mesh = meta.get("mesh", {})
    mesh_type = mesh.get("type")
    if mesh_type not in REQUIRED_PARAMETERS:
        problems.append(f"{folder / 'parameters.json'}: mesh.type must be one of "
                        f"{sorted(REQUIRED_PARAMETERS)}, got {mesh_type!r}")
        raise DataSetError(problems)
    values, units, sources = _parameters(meta.get("parameters", {}), folder / "parameters.json",
                                         REQUIRED_PARAMETERS[mesh_type], problems)
    options, option_sources = _options(meta.get("options", {}), folder / "parameters.json", problems)
    forward = reverse = None
    if mesh_type == "tca":
        forward = _read_polynomials(folder / mesh.get("forward", "forward.csv"), problems)
        reverse = _read_polynomials(folder / mesh.get("reverse", "reverse.csv"), problems)
        if forward is not None and reverse is not None and forward.shape != reverse.shape:
            problems.append(f"{folder}: forward and reverse tables have different step counts "
                            f"({forward.shape[0] + 1} and {reverse.shape[0] + 1} rows)")
    if mesh_type == "tca" and values.get("gte_sign", -1.0) not in (-1.0, 1.0):
        problems.append(f"{folder / 'parameters.json'}:{_line_of(folder / 'parameters.json', 'gte_sign')}:"
                        f" parameter 'gte_sign' must be -1 or +1, got {values['gte_sign']!r}")
    if problems:
        raise DataSetError(problems)
    return DataSet(meta.get("name", folder.name), mesh_type, values, units, sources, forward, reverse, options,
                   option_sources)


def _read_json(path: Path, problems: list[str]):
    try:
        return json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        problems.append(f"{path}:{exc.lineno}: not valid JSON ({exc.msg})")
    except OSError as exc:
        problems.append(f"{path}: cannot read ({exc})")
    return None


def _line_of(path: Path, key: str) -> int:
    for number, line in enumerate(path.read_text().splitlines(), 1):
        if f'"{key}"' in line:
            return number
    return 0


def _parameters(entries: dict, path: Path, required, problems):
    values, units, sources = {}, {}, {}
    for key, entry in entries.items():
        where = f"{path}:{_line_of(path, key)}"
        if not isinstance(entry, dict) or not {"value", "unit", "source"} <= set(entry):
            problems.append(f"{where}: parameter {key!r} needs value, unit and source")
            continue
        value = entry["value"]
        if not isinstance(value, (int, float)) or not math.isfinite(value):
            problems.append(f"{where}: parameter {key!r} has non-finite or non-numeric value {value!r}")
            continue
        if not str(entry["source"]).startswith(SOURCE_TAGS):
            problems.append(f"{where}: parameter {key!r} source must start with one of "
                            f"{SOURCE_TAGS}, got {entry['source']!r}")
        values[key], units[key], sources[key] = float(value), entry["unit"], entry["source"]
    for key in required:
        if key not in entries:
            problems.append(f"{path}: missing parameter {key!r}")
    return values, units, sources


def _options(entries, path: Path, problems):
    """The ``"options"`` section: each known option ``{"value", "source"}`` with an allowed value."""
    options = {name: allowed[0] for name, allowed in OPTIONS.items()}
    sources = {}
    if not isinstance(entries, dict):
        problems.append(f"{path}: 'options' must be an object, got {type(entries).__name__}")
        return options, sources
    for key, entry in entries.items():
        where = f"{path}:{_line_of(path, key)}"
        if key not in OPTIONS:
            problems.append(f"{where}: unknown option {key!r} (known: {', '.join(OPTIONS)})")
        elif not isinstance(entry, dict) or not {"value", "source"} <= set(entry):
            problems.append(f"{where}: option {key!r} needs value and source")
        elif entry["value"] not in OPTIONS[key]:
            problems.append(f"{where}: option {key!r} must be one of {OPTIONS[key]}, got {entry['value']!r}")
        elif not str(entry["source"]).startswith(SOURCE_TAGS):
            problems.append(f"{where}: option {key!r} source must start with one of {SOURCE_TAGS},"
                            f" got {entry['source']!r}")
        else:
            options[key], sources[key] = entry["value"], entry["source"]
    return options, sources


def _read_polynomials(path: Path, problems: list[str]):
    """Read a polynomial table; the last row must repeat the first (one mesh period)."""
    try:
        lines = path.read_text().splitlines()
    except OSError as exc:
        problems.append(f"{path}: cannot read ({exc})")
        return None
    rows, header_seen, start, n_data = [], False, len(problems), 0
    for number, line in enumerate(lines, 1):
        text = line.strip()
        if not text or text.startswith("#"):
            continue
        cells = [c.strip() for c in text.split(",")]
        if not header_seen:
            header_seen = True
            missing = [c for c in POLY_COLUMNS if c not in cells]
            if missing or len(cells) != len(POLY_COLUMNS):
                problems.append(f"{path}:{number}: header must be {','.join(POLY_COLUMNS)}"
                                f" (missing: {', '.join(missing) or 'none'})")
                return None
            continue
        n_data += 1
        if len(cells) != len(POLY_COLUMNS):
            problems.append(f"{path}:{number}: expected {len(POLY_COLUMNS)} columns, got {len(cells)}")
            continue
        try:
            numbers = [float(c) for c in cells]
        except ValueError:
            problems.append(f"{path}:{number}: non-numeric value in {text!r}")
            continue
        if not all(math.isfinite(v) for v in numbers):
            problems.append(f"{path}:{number}: non-finite value in {text!r}")
            continue
        rows.append((number, numbers))
    if not header_seen:
        problems.append(f"{path}: no header line")
        return None
    if n_data < 5 or n_data % 2 == 0:
        problems.append(f"{path}: need an odd number >= 5 of mesh-step rows (first = last), got {n_data}")
    if len(problems) > start:
        return None
    table = np.array([r[1][1:] for r in rows])
    if not np.allclose(table[0], table[-1], rtol=1e-12, atol=0.0):
        problems.append(f"{path}:{rows[-1][0]}: last mesh step must equal the first (one mesh period:"
                        f" steps 1 and {len(rows)} coincide)")
        return None
    return table[:-1].copy()
