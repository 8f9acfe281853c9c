"""The host's exit after SBGMesh.fmu.

pythonfmu 0.7.0's binary releases its interpreter state twice at exit (a C++ static destructor, then
the ``onLibraryUnload`` destructor on the destroyed ``shared_ptr``): a 4-byte write into a freed
heap block that made some host processes abort ("corrupted double-linked list"); and in a non-Python
host its static destructor finalises the interpreter after other libraries' destructors. The build
makes the binary leave the state alone at exit (:mod:`fmu_build.teardown`); checked here on the ELF
level, with valgrind's memcheck (the invalid access is seen in every run of the unfixed binary, none
with the fix), with 200 fresh fmpy host processes and 50 C host processes that exit normally. pythonfmu's loader also releases, at
every fmi2Instantiate, one reference to the entry module's globals it does not own; each slave
instance balances it (:func:`fmiglue.pythonfmu070.keep_entry_module_globals`), checked directly here. The
binary is also marked NODELETE (:func:`fmu_build.teardown.keep_loaded`: a host's dlclose unmapped the
code pythonfmu's worker thread still ran), checked on the ELF level."""
import gc
import os
import re
import shutil
import struct
import subprocess
import sys
from pathlib import Path

import pytest

from fmu_build import teardown
from sbg_fmi.driver import Driver

PERIOD = 60.0 / (12 * 15688.0)


def _pythonfmu_binary() -> bytes:
    from pythonfmu import builder
    return next((Path(builder.HERE) / "resources" / "binaries" / "linux64").glob("*.so")).read_bytes()


def _unload_address(elf: bytes) -> int:
    return teardown._symbol_value(elf, teardown._sections(elf), teardown.UNLOAD_SYMBOL)


def test_pythonfmu_binary_calls_its_unload_destructor_at_exit_and_the_fix_drops_only_that_call():
    original = _pythonfmu_binary()
    before = teardown.fini_targets(original)
    assert _unload_address(original) in before  # the defect is there to fix (pythonfmu 0.7.0)
    fixed, changed = teardown.remove_unload_destructor(original)
    assert changed
    assert teardown.fini_targets(fixed) == [t for t in before if t != _unload_address(original)]
    assert len(fixed) == len(original)
    changed_bytes = [i for i, (a, b) in enumerate(zip(original, fixed)) if a != b]
    assert len(changed_bytes) <= 8 and max(changed_bytes) - min(changed_bytes) < 8  # one dynamic-section value
    assert teardown.remove_unload_destructor(fixed) == (fixed, False)  # idempotent


def test_pythonfmu_binary_destroys_its_state_at_exit_and_the_fix_registers_the_empty_fini_instead():
    original = _pythonfmu_binary()
    assert teardown.state_destructor_registered(original)
    fixed, changed = teardown.skip_state_destructor(original)
    assert changed and not teardown.state_destructor_registered(fixed)
    changed_bytes = [i for i, (a, b) in enumerate(zip(original, fixed)) if a != b]
    assert max(changed_bytes) - min(changed_bytes) < 16  # one relocation entry
    assert teardown.fini_targets(fixed) == teardown.fini_targets(original)
    assert teardown.skip_state_destructor(fixed) == (fixed, False)


def test_binary_whose_fini_is_not_empty_is_refused():
    elf = bytearray(_pythonfmu_binary())
    fini = teardown._dynamic_entries(bytes(elf))[teardown._DT_FINI][1]
    elf[teardown._file_offset(bytes(elf), fini) + 4] ^= 0xFF
    with pytest.raises(teardown.BinaryLayoutError, match="not an empty function"):
        teardown.skip_state_destructor(bytes(elf))


def test_pythonfmu_binary_can_be_unmapped_by_dlclose_and_the_fix_keeps_it_loaded():
    original = _pythonfmu_binary()
    assert not teardown.stays_loaded(original)
    fixed, changed = teardown.keep_loaded(original)
    assert changed and teardown.stays_loaded(fixed)
    changed_bytes = [i for i, (a, b) in enumerate(zip(original, fixed)) if a != b]
    assert max(changed_bytes) - min(changed_bytes) < 16  # one dynamic entry, the former terminator
    assert teardown.fini_targets(fixed) == teardown.fini_targets(original)
    assert teardown.keep_loaded(fixed) == (fixed, False)


def test_dynamic_section_without_a_spare_slot_is_refused():
    elf = bytearray(_pythonfmu_binary())
    start, size = teardown._dynamic_segment(bytes(elf))
    end = next(pos for pos in range(start, start + size, 16) if not any(elf[pos:pos + 16]))
    struct.pack_into("<qQ", elf, end + 16, 21, 0)  # a DT_DEBUG entry after the terminator
    with pytest.raises(teardown.BinaryLayoutError, match="no spare DT_NULL slot"):
        teardown.keep_loaded(bytes(elf))


def test_built_fmu_binary_leaves_its_interpreter_state_alone_at_exit(unzipdir):
    elf = (Path(unzipdir) / "binaries" / "linux64" / "SBGMesh.so").read_bytes()
    assert _unload_address(elf) is not None
    assert _unload_address(elf) not in teardown.fini_targets(elf)
    assert teardown.fini_targets(elf)  # pythonfmu's other exit destructor (its static objects) still runs
    assert not teardown.state_destructor_registered(elf)
    assert teardown.stays_loaded(elf)
    assert teardown.fix_exit(elf) == (elf, False)


def test_binary_without_the_unload_destructor_is_left_unchanged():
    import _ctypes

    elf = Path(_ctypes.__file__).read_bytes()
    assert teardown.remove_unload_destructor(elf) == (elf, False)


@pytest.mark.parametrize("data, message", [(b"MZ\x90\x00" + bytes(60), "not an ELF file"),
                                           (b"\x7fELF\x01\x01" + bytes(58), "not a 64-bit little-endian ELF")])
def test_file_that_is_not_a_64_bit_elf_is_refused_with_what_it_is(data, message):
    with pytest.raises(teardown.BinaryLayoutError, match=message):
        teardown.remove_unload_destructor(data)


def test_unload_destructor_in_the_middle_of_the_exit_array_is_refused():
    elf = bytearray(_pythonfmu_binary())
    pos, size = teardown._dynamic_entries(bytes(elf))[teardown._DT_FINI_ARRAYSZ]
    struct.pack_into("<Q", elf, pos + 8, size + 8)  # a third (empty) entry after onLibraryUnload
    with pytest.raises(teardown.BinaryLayoutError, match="neither the first nor the last"):
        teardown.remove_unload_destructor(bytes(elf))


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


INSTANTIATE_ONLY = """
import sys
from fmpy import read_model_description
from fmpy.fmi2 import FMU2Slave
md = read_model_description(sys.argv[1])
keep = []
for k in range(2):
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=sys.argv[1], instanceName=f"i{k}",
                    modelIdentifier=md.coSimulation.modelIdentifier)
    fmu.instantiate()
    keep.append(fmu)
print("ok", flush=True)
"""  # exits normally: the exit handlers are what is checked


def _memcheck_errors_in_binary(unzipdir: str, log_dir: Path) -> tuple[list[str], str]:
    """valgrind memcheck's invalid-access records of an instantiate-only fmpy host that are the FMU
    binary's (the faulting frame, or the block's allocation or release, in SBGMesh.so), and the
    host's output. Numba's JIT is off (its LLVM start-up is too slow under memcheck; the kernels are
    not run) and Python allocates with malloc, so that memcheck sees every block."""
    env = dict(os.environ, NUMBA_DISABLE_JIT="1", PYTHONMALLOC="malloc")
    proc = subprocess.run(["valgrind", "--tool=memcheck", "--num-callers=40", f"--log-file={log_dir}/vg.%p.txt",
                           sys.executable, "-c", INSTANTIATE_ONLY, unzipdir],
                          capture_output=True, text=True, env=env, timeout=1800)
    records = []
    for log in log_dir.glob("vg.*.txt"):
        pid = log.stem.split(".")[1]
        for record in log.read_text().split(f"=={pid}== \n"):
            if not re.search(r"==\d+== (Invalid|Mismatched|Source and destination)", record):
                continue
            lines = record.splitlines()
            top = next((line for line in lines if " at 0x" in line), "")
            block = record[record.find("Address"):] if "Address" in record else ""
            if "SBGMesh.so" in top or "SBGMesh.so" in block:
                records.append(record)
    return records, proc.stdout + proc.stderr[-2000:]


@pytest.mark.slow
def test_memcheck_finds_the_double_release_in_pythonfmus_binary_and_nothing_in_the_fixed_one(unzipdir, tmp_path):
    assert shutil.which("valgrind"), "valgrind is needed (.ci/run installs it: apt-get install valgrind)"
    fixed, out = _memcheck_errors_in_binary(unzipdir, tmp_path)
    assert "ok" in out, out
    assert fixed == [], "\n".join(fixed)
    # the control: the same host on pythonfmu's own binary shows the use-after-free at exit
    control = tmp_path / "unfixed"
    shutil.copytree(unzipdir, control / "fmu")
    (control / "fmu" / "binaries" / "linux64" / "SBGMesh.so").write_bytes(_pythonfmu_binary())
    unfixed, out = _memcheck_errors_in_binary(str(control / "fmu"), control)
    assert "ok" in out, out
    assert any("finalizePythonInterpreter" in r and "free'd" in r for r in unfixed), "\n".join(unfixed) or out


HOST = """
import sys
from sbg_fmi.driver import Driver
for k in range(4):
    fmu = Driver(sys.argv[1], {"stiffness_model": "average"}, instance_name=f"i{k}")
    assert fmu.do_step(1e-6) == 0, fmu.messages
    fmu.free()
print("ok", flush=True)
"""  # ends with the interpreter's normal teardown: no os._exit
PROCESSES = 200
"""Fresh host processes. Measured before the fix: 7 of 100 and 15 of 200 died by SIGABRT (44 of 200
hosts that only instantiated); at 7 % all 200 passing by chance has a probability of about 5e-7."""


C_HOST_PROCESSES = 50
"""C host processes. Measured before :func:`fmu_build.teardown.skip_state_destructor`: 1 SIGSEGV at exit
in about 110 (2 of 40 before any fix); the ELF-level tests above are the deterministic guard."""


@pytest.mark.slow
def test_c_host_processes_exit_normally(fmu_file):
    from harness.interop import matrix as interop

    scenario = interop.Scenario(steps=20)
    for k in range(C_HOST_PROCESSES):
        outputs = interop.run_c_host(fmu_file, scenario, sys.executable)
        assert outputs["exit_status"] == 0, f"C host run {k + 1}: exit status {outputs['exit_status']}"


@pytest.mark.slow
def test_fresh_host_processes_instantiate_step_free_and_exit_normally_without_a_signal(fmu_file, tmp_path):
    from concurrent.futures import ThreadPoolExecutor

    from fmpy import extract

    unzipdir = extract(str(fmu_file), str(tmp_path / "unzipped"))

    def host(_):
        proc = subprocess.run([sys.executable, "-c", HOST, unzipdir], capture_output=True, text=True,
                              cwd=tmp_path, timeout=900)
        return proc.returncode, proc.stdout.strip(), proc.stderr[-500:]

    with ThreadPoolExecutor(2) as pool:
        runs = list(pool.map(host, range(PROCESSES)))
    failed = [(code, err) for code, out, err in runs if code != 0 or out != "ok"]
    assert failed == [], f"{len(failed)} of {PROCESSES} host processes failed: {failed[:3]}"
