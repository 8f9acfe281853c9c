"""Instances are independent and cost nothing once freed: two threads at once compute bit for bit what each
computes alone; 1000 instantiate/free cycles do not grow the process; repeated ``simulate_fmu`` calls,
each on a fresh extraction, leave no copy of the binary mapped; 200 host processes exit normally
(slow). Each case runs in its own process (``contract_host.py``).
"""
import json
import subprocess
import sys

import pytest
from contract_fixtures import contract_unzipdirs, kind, run_case  # noqa: F401 - fixtures

CONFIGS = [  # two instances that share nothing but the binary: other modes, stiffness models and inputs
    {"mode": "prescribed", "stiffness_model": "adaptive", "T_m": 89.5, "n_s": 36709.92},
    {"mode": "free", "stiffness_model": "average", "T_m": 150.0, "T_l": 420.0, "n_s": 20000.0},
]


def test_two_instances_stepped_in_two_threads_at_once_equal_each_run_alone_bit_for_bit(contract_unzipdirs, kind):
    report = run_case(contract_unzipdirs[kind], "threads", configs=CONFIGS, steps=300)
    assert report["inits"] == [0, 0]
    assert all(row[0] == 0 for run in report["concurrent"] for row in run)
    assert report["concurrent"] == report["serial"]
    assert report["serial"][0] != report["serial"][1]  # the two configurations differ, so mixing would show


def test_1000_instantiate_free_cycles_grow_the_resident_set_by_less_than_1_mb(contract_unzipdirs, kind):
    report = run_case(contract_unzipdirs[kind], "cycles", cycles=1000)
    growth = report["rss_after_kib"] - report["rss_before_kib"]
    assert growth < 1024, f"RSS grew by {growth} KiB over 1000 cycles"


_SIMULATE_REPEATEDLY = """
import gc, json, os, sys
from fmpy import read_model_description, simulate_fmu
fmu, calls = sys.argv[1], int(sys.argv[2])
library = read_model_description(fmu).coSimulation.modelIdentifier + ".so"
def rss():
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") // 1024
def mapped():
    with open("/proc/self/maps") as f:
        return len({line.split()[-1] for line in f if line.rstrip().endswith(library)})
def run():
    simulate_fmu(fmu, stop_time=1e-3, output_interval=1e-4, output=["DTE"])
for _ in range(5):
    run()
gc.collect()
before = rss()
for _ in range(calls):
    run()
gc.collect()
print(json.dumps({"rss_before_kib": before, "rss_after_kib": rss(), "mapped_copies": mapped()}))
"""


GROWTH_PER_CALL_KIB = 32
"""Bound on the resident-set growth per ``simulate_fmu`` call [KiB]. fmpy itself grows the process by
2-5 KiB per FMU object it makes (measured: 400 ``FMU3Slave`` constructions and ``freeLibrary``, no
FMI call, grew it by 2.0 MiB; the same 400 load / instantiate / free / unload cycles through ctypes by
0.13 MiB); a copy of the binary left mapped costs ~280 KiB per call (SBGMesh.fmu: 28.7 and 46.2 MiB per 100 in two runs)."""


def test_repeated_simulate_fmu_calls_on_fresh_extractions_leave_no_copy_mapped_and_no_growth(native_fmus, kind):
    calls = 100
    proc = subprocess.run([sys.executable, "-c", _SIMULATE_REPEATEDLY, str(native_fmus[kind]), str(calls)],
                          capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, f"exit status {proc.returncode}: {proc.stderr[-2000:]}"
    report = json.loads(proc.stdout.strip().splitlines()[-1])
    assert report["mapped_copies"] == 0  # fmpy's dlclose unmapped every extraction's copy
    growth = report["rss_after_kib"] - report["rss_before_kib"]
    assert growth < calls * GROWTH_PER_CALL_KIB, f"RSS grew by {growth} KiB over {calls} simulate_fmu calls"


_ONE_HOST = """
import sys
from fmpy import simulate_fmu
result = simulate_fmu(sys.argv[1], stop_time=2e-3, output_interval=1e-4, output=["DTE", "DMT"])
print(len(result), float(result["DMT"][-1]))
"""


@pytest.mark.slow
def test_200_fresh_host_processes_each_instantiate_step_free_and_exit_normally(native_fmus):
    failures = []
    fmus = [native_fmus[k] for k in sorted(native_fmus)]
    for i in range(200):
        fmu = fmus[i % len(fmus)]
        proc = subprocess.run([sys.executable, "-c", _ONE_HOST, str(fmu)], capture_output=True, text=True,
                              timeout=300)
        if proc.returncode or not proc.stdout.startswith("21 "):
            failures.append((i, fmu.name, proc.returncode, proc.stderr[-300:]))
    assert not failures, f"{len(failures)} of 200 host processes failed: {failures[:5]}"
