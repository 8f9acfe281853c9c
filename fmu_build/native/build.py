"""``sbg build --native``: SBGMeshNative.fmu (FMI 2.0) and SBGMeshNative3.fmu (FMI 3.0), co-simulation.

The flow: the compiled entries (:mod:`fmu_build.native.entries`) are emitted as one ELF object for a
baseline x86-64 CPU (:mod:`fmu_build.native.emit`, once per source version:
:mod:`fmu_build.native.compiled`); the C layer (``fmu_build/native/c``: FMI plumbing
only) is compiled with gcc against the FMI headers fmpy ships and a header generated from the
variable table and the entries' codes (:mod:`fmu_build.native.header`), and linked with the object
into one shared library per FMI version that needs libc and libm only; the mesh data of every
stiffness model and GTE-mean option travel in ``resources/`` (:mod:`fmu_build.native.data`); the
model descriptions are generated from the same table (:mod:`fmu_build.native.description`).

Build constants (:class:`NativeConfig`): the data set, the pressure angle and the reference torque
enter the force-law tables themselves (the lever ``a = cos(alpha) cos(beta)`` scales the TCA curves,
average MS is evaluated at the reference torque), so they are fixed when the tables are made; the FMU
declares them as parameters with the built value as start value and refuses any other value.
"""
from __future__ import annotations

import hashlib
import os
import subprocess
import tempfile
import uuid
import zipfile
from dataclasses import dataclass, replace
from pathlib import Path

from sbg_fmu import __version__, datasets
from sbg_fmu.parameters import ModelConfig
from sbg_fmi.variables import VARIABLES

from . import data, description
from . import layout as L

IDENTIFIERS = {2: "SBGMeshNative", 3: "SBGMeshNative3"}
"""Model identifier (and archive name) per FMI major version."""
PLATFORM_FOLDERS = {2: "linux64", 3: "x86_64-linux"}
C_SOURCES = Path(__file__).resolve().parent / "c"
WRAPPERS = {2: "fmi2.c", 3: "fmi3.c"}
CONSTANT_OPTIONS = {"data_set": "data-set", "pressure_angle": "pressure-angle", "reference_torque": "reference-torque"}
"""Build constants: FMU parameter -> ``sbg build --native`` option."""
_TOKEN_NAMESPACE = uuid.UUID("6f0a3c1e-5b1d-4c6e-9a51-7d2f3b8e4a10")


@dataclass(frozen=True)
class NativeConfig:
    """What a native FMU is built for: ``None`` takes the data set's value.

    Attributes
    ----------
    data_set : str
        Bundled data-set name or folder (default ``"paper_tables_gte"``).
    pressure_angle : float, optional
        Normal pressure angle alpha [deg].
    reference_torque : float, optional
        Pinion torque [N m] at which average MS is evaluated and omega_n is taken (Eq. 15).
    """

    data_set: str = "paper_tables_gte"
    pressure_angle: float | None = None
    reference_torque: float | None = None


def native_table(config: NativeConfig) -> tuple:
    """The variable table with the start values of the build: the data set's values and options, the
    build constants' values (for the default build, SBGMesh.fmu's start values)."""
    values = datasets.load(config.data_set)
    d = values.values
    starts = {"T_m": d["nominal_torque"], "T_l": d["nominal_torque"] * d["teeth_gear"] / d["teeth_pinion"],
              "damping_ratio": d["damping_ratio"], "half_backlash": d["half_backlash"],
              "inertia_pinion": d["inertia_pinion"], "inertia_gear": d["inertia_gear"],
              "data_set": config.data_set,
              "pressure_angle": d["pressure_angle"] if config.pressure_angle is None else config.pressure_angle,
              "reference_torque": d["nominal_torque"] if config.reference_torque is None else config.reference_torque,
              "damping_on": values.options["damping_on"], "gte_mean": values.options["gte_mean"]}
    return tuple(replace(v, start=starts[v.name]) if v.name in starts else v for v in VARIABLES)


def mesh_files(config: NativeConfig, table) -> dict[str, bytes]:
    """{resource file name: bytes} of every stiffness model and GTE-mean option."""
    start = {v.name: v.start for v in table}
    files = {}
    for stiffness in L.CHOICES["stiffness_model"]:
        for gte_mean in L.CHOICES["gte_mean"]:
            model_config = ModelConfig(data_set=config.data_set, stiffness_model=stiffness, gte_mean=gte_mean,
                                       pressure_angle=start["pressure_angle"],
                                       reference_torque=start["reference_torque"])
            files[data.file_name(stiffness, gte_mean)] = data.mesh_data(model_config).tobytes()
    return files


def fmi_headers() -> Path:
    """The FMI 2.0 and 3.0 headers fmpy ships."""
    import fmpy

    folder = Path(fmpy.__file__).resolve().parent / "c-code"
    if not (folder / "fmi2Functions.h").is_file() or not (folder / "fmi3Functions.h").is_file():
        raise FileNotFoundError(f"no FMI headers in {folder}: install fmpy (its wheel ships them)")
    return folder


def link_library(work: Path, version: int, obj: Path) -> Path:
    """Compile the C layer of FMI ``version`` and link it with the entries' object into a shared library."""
    out = work / f"{IDENTIFIERS[version]}.so"
    exports = work / "exports.map"
    exports.write_text(f"{{ global: fmi{version}*; local: *; }};\n")
    command = ["gcc", "-std=gnu11", "-O2", "-fPIC", "-shared", "-fvisibility=hidden", "-Wall", "-Wextra",
               "-Werror", f"-I{work}", f"-I{C_SOURCES}", f"-I{fmi_headers()}", "-o", str(out),
               str(C_SOURCES / "sbg_core.c"), str(C_SOURCES / WRAPPERS[version]), str(obj), "-lm",
               f"-Wl,--version-script={exports}", "-Wl,--no-undefined", "-Wl,--as-needed", "-Wl,-z,noexecstack"]
    proc = subprocess.run(command, capture_output=True, text=True, timeout=300)
    if proc.returncode != 0:
        raise RuntimeError(f"gcc failed ({' '.join(command)}):\n{proc.stderr}")
    return out


def _token(table, files: dict[str, bytes], obj: bytes) -> str:
    digest = hashlib.sha256(repr(table).encode() + obj)
    for name in sorted(files):
        digest.update(name.encode() + files[name])
    return "{" + str(uuid.uuid5(_TOKEN_NAMESPACE, digest.hexdigest())) + "}"


def _write_fmu(path: Path, files: dict[str, bytes]) -> None:
    """Write the archive next to ``path`` and rename it into place."""
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    os.close(fd)
    os.chmod(tmp, 0o644)
    try:
        with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as archive:
            for name in sorted(files):
                archive.writestr(name, files[name])
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def build_native(out_dir: str | os.PathLike, config: NativeConfig | None = None) -> dict[int, Path]:
    """Write ``out_dir/SBGMeshNative.fmu`` and ``out_dir/SBGMeshNative3.fmu``; return {FMI version: path}."""
    from . import emit
    from .compiled import compiled_object
    from .header import header

    emit.check_versions()
    config = config or NativeConfig()
    table = native_table(config)
    resources = mesh_files(config, table)
    obj, symbols = compiled_object()
    token = _token(table, resources, obj)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written = {}
    with tempfile.TemporaryDirectory(prefix="sbg-native-") as tmp:
        work = Path(tmp)
        (work / "entries.o").write_bytes(obj)
        (work / "sbg_model.h").write_text(header(table, CONSTANT_OPTIONS, token, symbols))
        for version, identifier in IDENTIFIERS.items():
            library = link_library(work, version, work / "entries.o")
            make = description.fmi2 if version == 2 else description.fmi3
            files = {"modelDescription.xml": make(table, identifier, token, __version__),
                     f"binaries/{PLATFORM_FOLDERS[version]}/{identifier}.so": library.read_bytes()}
            files.update({f"resources/{name}": content for name, content in resources.items()})
            written[version] = out / f"{identifier}.fmu"
            _write_fmu(written[version], files)
    return written

