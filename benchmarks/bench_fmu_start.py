"""Benchmark: cold start of SBGMesh.fmu in a new process, with the compiled kernels bundled vs without.

Workload: ``fmpy.simulate_fmu(FMU)`` with its default experiment (0.1 s, about 310 mesh periods) in a
new Python process; fmpy extracts the FMU to a new temporary folder on every call. Variants:

- *bundled* (the FMU as built): numba loads the kernels from the cache files that travel in
  ``resources/sbg_fmu/__pycache__`` (:mod:`fmu_build.kernels`);
- *without* (baseline): the same FMU with those files removed, so numba compiles every kernel;
- *warm*: ``simulate_fmu`` on a folder extracted and run before (what a host that reuses an
  extraction sees; numba's cache there is filled either way).

Printed: the CPU time (user + system) and wall time of each child process, and the ratio
without/bundled. Target: a cold start of about 3 s or less on the machine that built it.

Run: ``python benchmarks/bench_fmu_start.py [--fmu PATH] [--repeat N]``.
"""
from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import tempfile
import time
import zipfile
from pathlib import Path

CHILD = "import sys; from fmpy import simulate_fmu; simulate_fmu(sys.argv[1])"


def without_kernels(fmu: Path, dest: Path) -> Path:
    """A copy of ``fmu`` without its bundled numba cache files."""
    with zipfile.ZipFile(fmu) as src, zipfile.ZipFile(dest, "w", zipfile.ZIP_DEFLATED) as out:
        for info in src.infolist():
            if "/__pycache__/" not in info.filename:
                out.writestr(info, src.read(info))
    return dest


def start(target: str) -> tuple[float, float]:
    """(CPU s, wall s) of a new process running ``simulate_fmu(target)``."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    env = {k: v for k, v in os.environ.items() if k not in ("NUMBA_CACHE_DIR", "NUMBA_DISABLE_JIT")}
    subprocess.run([sys.executable, "-c", CHILD, target], check=True, capture_output=True, env=env,
                   cwd=tempfile.gettempdir())
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime), wall


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fmu", help="SBGMesh.fmu to time (default: build one)")
    parser.add_argument("--repeat", type=int, default=2, help="cold starts per variant (default 2)")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        if args.fmu:
            fmu = Path(args.fmu)
        else:
            from fmu_build.build import build
            fmu = build(tmp)
        bare = without_kernels(fmu, tmp / "SBGMesh-without-kernels.fmu")
        with zipfile.ZipFile(fmu) as z:
            bundled = sum(name.endswith((".nbi", ".nbc")) for name in z.namelist())
        print(f"{fmu}: {bundled} numba cache files bundled")
        results = {}
        for name, target in (("without", bare), ("bundled", fmu)):
            runs = [start(str(target)) for _ in range(args.repeat)]
            results[name] = min(cpu for cpu, _ in runs)
            print(f"cold start, {name:8s}: CPU {', '.join(f'{c:.1f}' for c, _ in runs)} s;"
                  f" wall {', '.join(f'{w:.1f}' for _, w in runs)} s")
        folder = tmp / "extracted"
        zipfile.ZipFile(fmu).extractall(folder)
        start(str(folder))  # fills numba's cache there if anything was missing
        warm = [start(str(folder)) for _ in range(args.repeat)]
        print(f"warm start (reused extraction): CPU {', '.join(f'{c:.1f}' for c, _ in warm)} s;"
              f" wall {', '.join(f'{w:.1f}' for _, w in warm)} s")
        print(f"ratio cold start CPU without / bundled: {results['without'] / results['bundled']:.1f}x")


if __name__ == "__main__":
    main()
