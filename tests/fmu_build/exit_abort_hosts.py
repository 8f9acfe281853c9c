"""Diagnostic harness of the exit abort (docs/interoperability.md, "The abort at a host's exit").

``python tests/fmu_build/exit_abort_hosts.py VARIANT N UNZIPDIR`` runs N fresh processes of one host
variant, one after another, on an extracted SBGMesh.fmu and prints the exit codes (-6: SIGABRT).
Variants: ``free`` (fmpy: instantiate, step, terminate, free), ``nofree`` (the same without
fmi2FreeInstance), ``instantiate`` (fmi2Instantiate only, then scipy's CubicSpline), ``direct`` (the
extracted slave class driven without the FMU's binary, then CubicSpline). Not a test: a measurement.
The cause is found and removed at build time (fmu_build/teardown.py); to see the abort again, copy
pythonfmu's own ``resources/binaries/linux64/libpythonfmu-export.so`` over the extracted
``binaries/linux64/SBGMesh.so``.
"""
import collections
import subprocess
import sys

_SPLINE = ("import numpy as np\nfrom scipy.interpolate import CubicSpline\n"
           "CubicSpline(np.linspace(0, 1, 9), np.sin(np.linspace(0, 1, 9)))\n")
_FMPY = "import sys\nfrom fmu_build.driver import Driver\nkeep = []\n"
_STEP = ("for k in range(4):\n"
         "    fmu = Driver(sys.argv[1], {'stiffness_model': 'average'}, instance_name=f'i{k}')\n"
         "    assert fmu.do_step(1e-6) == 0, fmu.messages\n")
HOSTS = {
    "free": _FMPY + _STEP + "    fmu.free()\n",
    "nofree": _FMPY + _STEP + "    fmu._call(fmu.fmu.terminate); keep.append(fmu)\n",
    "instantiate": _FMPY + (
        "from fmpy import read_model_description\nfrom fmpy.fmi2 import FMU2Slave\n"
        "from fmu_build.driver import logging_callbacks\nmd = read_model_description(sys.argv[1])\n"
        "for k in range(4):\n"
        "    fmu = FMU2Slave(guid=md.guid, unzipDirectory=sys.argv[1], instanceName=f'i{k}',\n"
        "                    modelIdentifier=md.coSimulation.modelIdentifier)\n"
        "    cb = logging_callbacks(lambda *m: None)\n"
        "    fmu.instantiate(callbacks=cb, loggingOn=True)\n"
        "    keep.append((fmu, cb))\n") + _SPLINE,
    "direct": _FMPY + (
        "sys.path.insert(0, sys.argv[1] + '/resources')\nfrom fmpy import read_model_description\n"
        "import sbgmesh_fmu\n"
        "for k in range(4):\n"
        "    read_model_description(sys.argv[1])\n"
        "    s = sbgmesh_fmu.SBGMesh(instance_name=f'i{k}', resources=sys.argv[1] + '/resources')\n"
        "    s.setup_experiment(0.0)\n"
        "    s.set_string([next(vr for vr, n in s._names['String'].items() if n == 'stiffness_model')],"
        " ['average'])\n"
        "    s.enter_initialization_mode(); s.exit_initialization_mode()\n"
        "    assert s.do_step(0.0, 1e-6)\n"
        "    s.terminate()\n") + _SPLINE,
}


def main(variant: str, n: int, unzipdir: str) -> None:
    codes = collections.Counter()
    for _ in range(n):
        proc = subprocess.run([sys.executable, "-c", HOSTS[variant] + "print('ok', flush=True)\n", unzipdir],
                              capture_output=True, text=True)
        codes[proc.returncode if proc.stdout.strip() == "ok" or proc.returncode else "no ok"] += 1
    print(f"{variant}: {n} processes, exit codes {dict(codes)}", flush=True)


if __name__ == "__main__":
    main(sys.argv[1], int(sys.argv[2]), sys.argv[3])
