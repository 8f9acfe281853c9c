"""With only the core dependencies (numpy, scipy, numba) the model, the analysis
package and the ``sbg`` command work, and a subcommand that needs an extra says so.

A fresh ``python -m venv --without-pip`` in tmp_path sees exactly the
distributions that pyproject.toml's ``dependencies`` require (and what they
require in turn), linked from this environment's site-packages by a ``.pth``
file, plus the source tree; no extra is visible, which the script checks first.
Linking instead of downloading keeps it offline and fast (a few seconds; the
numba cache of the source tree is reused).
"""
import json
import re
import subprocess
import sys
import tomllib
from importlib import metadata
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
EXTRA_MODULES = ("fmpy", "pythonfmu", "h5py", "tqdm", "dask", "distributed", "matplotlib")

SCRIPT = r"""
import importlib.util, json, sys
missing = [m for m in {extras!r} if importlib.util.find_spec(m) is None]
import numpy as np
import sbg_fmu
from sbg_fmu import Model, ModelConfig
model = Model(ModelConfig())
model.advance(20 * model.mesh_period())
dte = model.outputs()["DTE"]
from harness import analysis
lle_curve = analysis.lle_rosenstein(analysis.embed(np.load(sys.argv[1]), 2, 1), theiler=1, horizon=10)
from sbg.cli import main
analyze = main(["analyze", sys.argv[1], "--json", "--dim", "2", "--delay", "1", "--only", "lle"])
sweep = main(["sweep", "--torque", "89.5", "--out", sys.argv[2]])
print(json.dumps(dict(missing=missing, dte=dte, finite_curve=bool(np.isfinite(lle_curve.log_divergence).all()),
                      analyze=analyze, sweep=sweep, loaded=sorted(m for m in {extras!r} if m in sys.modules))))
"""


def requirement_names(dist_name: str) -> set[str]:
    """``dist_name`` and the distributions it requires without extras, recursively."""
    seen, todo = set(), [dist_name]
    while todo:
        name = re.split(r"[\s<>=!~\[;]", todo.pop(), maxsplit=1)[0].lower()
        if name in seen:
            continue
        seen.add(name)
        todo += [r for r in (metadata.requires(name) or []) if "extra ==" not in r]
    return seen


def core_site(target: Path, extra: tuple[str, ...] = ()) -> Path:
    """A directory of symlinks to the files of the core distributions only (and of ``extra`` ones)."""
    core = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["dependencies"]
    names = set().union(*(requirement_names(r) for r in (*core, *extra)))
    target.mkdir()
    for name in names:
        dist = metadata.distribution(name)
        tops = {Path(str(f)).parts[0] for f in dist.files if not str(f).startswith("..")}
        for top in tops:
            src = Path(dist.locate_file(top))
            if src.exists() and not (target / top).exists():
                (target / top).symlink_to(src)
    return target


def test_model_analysis_and_sbg_command_run_without_any_extra(tmp_path):
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True)
    site = next((venv / "lib").glob("python*/site-packages"))
    (site / "core.pth").write_text(f"{core_site(tmp_path / 'core')}\n{ROOT}\n")
    series = tmp_path / "henon.npy"
    x = np.empty(2000)
    u, v = 0.1, 0.1
    for i in range(2000):
        u, v = 1 - 1.4 * u * u + v, 0.3 * u
        x[i] = u
    np.save(series, x)
    proc = subprocess.run([str(venv / "bin" / "python"), "-c", SCRIPT.format(extras=EXTRA_MODULES),
                           str(series), str(tmp_path / "sweep")],
                          capture_output=True, text=True, cwd=tmp_path, timeout=600)
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    assert out["missing"] == list(EXTRA_MODULES)  # the environment really is core-only
    assert np.isfinite(out["dte"]) and out["finite_curve"]
    assert out["analyze"] == 0 and out["loaded"] == []
    assert out["sweep"] == 2 and "needs the optional package" in proc.stderr
