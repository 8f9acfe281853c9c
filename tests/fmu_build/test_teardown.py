"""The host's exit after SBGMesh.fmu. pythonfmu 0.7.0 releases, at every fmi2Instantiate, one reference
to the entry module's globals it does not own; each slave instance balances it
(:func:`fmiglue.slave.keep_entry_module_globals`), checked directly here. The abort some host processes
still die of at exit ("corrupted double-linked list", in the exit handlers of scipy's libgfortran) is
not removed by that: the slow test below measures it and is marked as the known failure it is. It is
not caused by fmi2FreeInstance (hosts that never free abort as often); see docs/interoperability.md."""
import gc
import subprocess
import sys
from pathlib import Path

import pytest

from fmu_build.driver import Driver

PERIOD = 60.0 / (12 * 15688.0)


def _cycle(unzipdir, name="teardown"):
    fmu = Driver(unzipdir, {"stiffness_model": "average"}, instance_name=name)
    assert fmu.do_step(PERIOD) == 0, fmu.messages
    fmu.free()


def _uncounted_referrers(unzipdir) -> int:
    """How many of the objects that refer to the entry module's globals are not counted in the
    globals' reference count (0 when the count is right)."""
    module = (Path(unzipdir) / "resources" / "slavemodule.txt").read_text().strip()
    namespace = vars(sys.modules[module])
    gc.collect()
    referrers = len(gc.get_referrers(namespace))  # the module, functions defined in it, this frame
    return max(0, referrers - (sys.getrefcount(namespace) - 1))  # -1: getrefcount's own argument


def test_instantiations_leave_every_reference_to_the_entry_modules_globals_counted(unzipdir):
    # Before the fix each instantiation left one more referrer than counted references (pythonfmu's
    # loader copies the entry class, whose functions refer to the globals, and releases one
    # reference): at the interpreter's teardown the dict was freed while still referred to.
    for k in range(4):
        _cycle(unzipdir, f"teardown{k}")
        assert _uncounted_referrers(unzipdir) == 0, f"after instance {k + 1}"


HOST = """
import sys
from fmu_build.driver import Driver
for k in range(4):
    fmu = Driver(sys.argv[1], {"stiffness_model": "average"}, instance_name=f"i{k}")
    assert fmu.do_step(1e-6) == 0, fmu.messages
    fmu.free()
print("ok", flush=True)
"""  # ends with the interpreter's normal teardown: no os._exit
PROCESSES = 200
"""Fresh host processes. Measured: 7 of 100 died by SIGABRT before keep_entry_module_globals, 15 of 200
with it; at 7 % all 200 passing by chance has a probability of about 5e-7."""


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason="known: some fmpy host processes abort at exit (corrupted heap found by"
                                       " libgfortran's exit handler); cause not found yet, issue 13 item 7")
def test_fresh_host_processes_instantiate_step_free_and_exit_normally_without_a_signal(fmu_file, tmp_path):
    from concurrent.futures import ThreadPoolExecutor

    from fmpy import extract

    unzipdir = extract(str(fmu_file), str(tmp_path / "unzipped"))

    def host(_):
        proc = subprocess.run([sys.executable, "-c", HOST, unzipdir], capture_output=True, text=True,
                              cwd=tmp_path, timeout=900)
        return proc.returncode, proc.stdout.strip(), proc.stderr[-500:]

    host(0)  # numba compiles the kernels into the extracted folder once
    with ThreadPoolExecutor(2) as pool:
        runs = list(pool.map(host, range(PROCESSES)))
    failed = [(code, err) for code, out, err in runs if code != 0 or out != "ok"]
    assert failed == [], f"{len(failed)} of {PROCESSES} host processes failed: {failed[:3]}"
