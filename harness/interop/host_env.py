"""The environment a non-Python FMI host (OMSimulator, Dymola, a C program) needs.

pythonfmu's binary (``binaries/linux64/<id>.so``) embeds CPython but is not
linked against it: it uses the interpreter's symbols (``_Py_NoneStruct``, ...)
as a Python host provides them. A host that is not a Python process must
preload the shared libpython, and the embedded interpreter must find its
standard library and the FMU's requirements (``resources/requirements.txt``).
:func:`host_environment` asks a Python interpreter (this one, or ``--python``)
where those are and checks that it holds the requirements; the command prints
one ``NAME=value`` line per variable, shell-quoted, to export before starting
the host (``set -a; eval "$(sbg host-env SBGMesh.fmu)"; set +a``; the command is :mod:`sbg.host_env`).
"""
from __future__ import annotations

import json
import subprocess
import sys
import zipfile
from pathlib import Path

_PROBE = r"""
import json, sys, sysconfig
from importlib import metadata
names = json.loads(sys.argv[1])
versions = {}
for name in names:
    try:
        versions[name] = metadata.version(name)
    except metadata.PackageNotFoundError:
        versions[name] = None
paths = sysconfig.get_paths()
print(json.dumps({"version": "%d.%d" % sys.version_info[:2], "base_prefix": sys.base_prefix,
                  "libdir": sysconfig.get_config_var("LIBDIR"), "soname": sysconfig.get_config_var("INSTSONAME"),
                  "ldlibrary": sysconfig.get_config_var("LDLIBRARY"),
                  "shared": bool(sysconfig.get_config_var("Py_ENABLE_SHARED")),
                  "site": list(dict.fromkeys([paths["purelib"], paths["platlib"]])), "versions": versions}))
"""


class HostEnvError(ValueError):
    """The environment cannot be given: the message says what is missing and what to install."""


def requirements(fmu: str | Path) -> dict[str, str | None]:
    """The FMU's ``resources/requirements.txt`` as {distribution: pinned version or None}."""
    fmu = Path(fmu)
    if not fmu.exists():
        raise HostEnvError(f"{fmu}: no such file or folder (give SBGMesh.fmu or its extracted folder)")
    try:
        if fmu.is_dir():
            text = (fmu / "resources" / "requirements.txt").read_text()
        else:
            with zipfile.ZipFile(fmu) as archive:
                text = archive.read("resources/requirements.txt").decode()
    except (OSError, KeyError, zipfile.BadZipFile) as exc:
        raise HostEnvError(f"{fmu}: no resources/requirements.txt ({exc}); is it an FMU built by sbg build?") from None
    pins = {}
    for line in text.splitlines():
        line = line.split("#")[0].strip()
        if line:
            name, _, version = line.partition("==")
            pins[name.strip()] = version.strip() or None
    return pins


def host_environment(fmu: str | Path, python: str | Path = sys.executable) -> tuple[dict[str, str], list[str]]:
    """({variable: value}, warnings) for running ``fmu`` in a non-Python host with ``python``'s
    interpreter and packages. HostEnvError if ``python`` has no shared libpython or lacks a requirement."""
    pins = requirements(fmu)
    try:
        probe = subprocess.run([str(python), "-c", _PROBE, json.dumps(sorted(pins))], capture_output=True,
                               text=True, timeout=120, check=True)
    except (OSError, subprocess.CalledProcessError) as exc:
        raise HostEnvError(f"cannot run the Python interpreter {python}: {exc}") from None
    info = json.loads(probe.stdout)
    candidates = [Path(info["libdir"] or "") / name for name in (info["soname"], info["ldlibrary"]) if name]
    library = next((c for c in candidates if info["shared"] and c.suffix != ".a" and c.is_file()), None)
    if library is None:
        raise HostEnvError(
            f"the Python {info['version']} at {info['base_prefix']} has no shared library libpython"
            f"{info['version']}.so (looked for {', '.join(map(str, candidates)) or 'none'}), which a non-Python"
            f" host must preload: use a Python built with --enable-shared (pyenv: PYTHON_CONFIGURE_OPTS="
            f"--enable-shared pyenv install {info['version']}; Debian/Ubuntu: apt install libpython"
            f"{info['version']}) and install the FMU's requirements.txt in it, then pass it as --python")
    missing = [name for name, version in info["versions"].items() if version is None]
    if missing:
        raise HostEnvError(f"the Python at {python} lacks the FMU's requirements {missing}: install them with"
                           f" `{python} -m pip install -r requirements.txt` (the file is in the FMU's resources/)")
    warnings = [f"{name} {info['versions'][name]} is installed, the FMU was built and tested with {pinned}"
                for name, pinned in pins.items() if pinned and info["versions"][name] != pinned]
    return {"LD_PRELOAD": str(library), "PYTHONHOME": info["base_prefix"],
            "PYTHONPATH": ":".join(info["site"])}, warnings

