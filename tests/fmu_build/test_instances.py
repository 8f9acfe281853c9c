"""Several instances in one process: independent; instantiate/free cycles: no unbounded memory growth."""
import gc

import numpy as np
import psutil

from sbg_fmi.driver import Driver
from fmu_helpers import OUTPUT_NAMES

PERIOD = 60.0 / (12 * 15688.0)


def _trace(fmu, steps):
    out = []
    for step in steps:
        assert fmu.do_step(step) == 0, fmu.messages
        out.append([fmu.get(*OUTPUT_NAMES)[n] for n in OUTPUT_NAMES])
    return np.array(out)


def test_two_interleaved_instances_equal_their_solo_runs(driver):
    a_set = {"mode": "prescribed", "stiffness_model": "average", "T_m": 120.0}
    b_set = {"mode": "free", "stiffness_model": "adaptive", "damping_ratio": 0.08}
    steps_a, steps_b = [PERIOD] * 30, [PERIOD * 0.6] * 30
    a, b = driver(a_set, instance_name="a"), driver(b_set, instance_name="b")
    interleaved_a, interleaved_b = [], []
    for sa, sb in zip(steps_a, steps_b):
        interleaved_a.append(_trace(a, [sa])[0])
        b.set(T_m=100.0)
        interleaved_b.append(_trace(b, [sb])[0])
    solo_a = _trace(driver(a_set), steps_a)
    solo_b_fmu = driver(b_set)
    solo_b_fmu.set(T_m=100.0)
    solo_b = _trace(solo_b_fmu, steps_b)
    assert np.array_equal(np.array(interleaved_a), solo_a)
    assert np.array_equal(np.array(interleaved_b), solo_b)
    assert a.errors() == [] and b.errors() == []


def _cycle(unzipdir):
    fmu = Driver(unzipdir, {"stiffness_model": "average"})
    assert fmu.do_step(PERIOD) == 0
    fmu.free()


def test_200_instantiate_free_cycles_do_not_grow_memory_without_bound(unzipdir):
    # Bound: 48 KiB a cycle. Measured here about 10-40 KiB a cycle; pythonfmu 0.7.0's loader
    # re-executes the entry module per fmi2Instantiate and keeps that class object alive (~5 KB),
    # and fmpy loads/unloads the shared library per instance.
    process = psutil.Process()
    for _ in range(20):  # warm-up: first-use allocations, caches
        _cycle(unzipdir)
    rss = []
    for k in range(200):
        _cycle(unzipdir)
        if k % 50 == 49:
            rss.append(process.memory_info().rss)
    gc.collect()
    live = [o for o in gc.get_objects() if type(o).__name__ == "SBGMesh"]
    assert live == []  # every slave instance (and with it its Model) was released
    growth = rss[-1] - rss[0]  # over the last 150 cycles
    print(f"RSS after 50/100/150/200 cycles [MiB]: {[round(r / 2**20, 1) for r in rss]}")
    assert growth < 150 * 48 * 1024, f"grew {growth / 2**20:.2f} MiB over 150 cycles"
