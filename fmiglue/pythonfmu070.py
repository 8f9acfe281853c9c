"""Every workaround of a pythonfmu 0.7.0 defect, in one place.

pythonfmu's C++ export library (``pythonfmu-export/src/pythonfmu/PySlaveInstance.cpp``, ``fmi2.cpp``)
has defects no Python code can fix, and a few that Python code can balance. Each workaround below
names its defect; all of them are made for pythonfmu :data:`SUPPORTED` exactly, and
:func:`check_version` refuses another version (at build time and when a slave is made), because a
balanced reference count or a binary patch that no longer matches its defect corrupts instead of
repairs.

1. **References released without owning them, when an exception leaves an FMI call.** The wrapper
   maps the exception to fmi2Fatal and, in ``cleanPyObject()``, releases its references to the slave
   class, the instance and its log queue, but keeps the pointers: the next call works on released
   objects (a crash at the third refusal in fmpy). :func:`balance_release` takes one reference of each
   before a refusal leaves (used by :class:`fmiglue.slave.TableSlave`).
2. **The entry module's globals released at every fmi2Instantiate.** ``findClass`` gets the globals
   with ``PyModule_GetDict`` (a borrowed reference), runs the module in them and ``Py_DECREF``\\ s
   them. :func:`keep_entry_module_globals` takes one reference per instance; until the instance is
   made, a function defined in the entry module keeps the globals alive, so the entry module's
   ``__init__`` (:data:`ENTRY_INIT`, written by :func:`fmu_build.build.entry_source`) must stay.
3. **The FMU's own pythonfmu copy shadows the host's.** The binary puts the FMU's ``resources/`` (a
   pythonfmu copy without the builder's binaries) at the head of ``sys.path`` before it imports the
   slave: a host process that had not imported pythonfmu yet keeps that copy, and a later FMU build in
   the same process writes an FMU without binaries. A host imports the real pythonfmu first
   (:mod:`sbg_fmi.driver` does, at import).
4. **The Linux binary's exit and unload paths**: its interpreter state is released twice at exit (a
   use-after-free), finalised in an exit handler after other libraries' destructors, and its code can
   be unmapped by ``dlclose`` under its never-joined worker thread. Patched at build time in the
   binary itself, which is checked against the known hash of pythonfmu 0.7.0's
   ``libpythonfmu-export.so`` first (:func:`fmu_build.teardown.patch_binary`).

Not fixable here (the native FMUs of ``fmu_build.native`` have none of them): every refusal outside
doStep is fmi2Fatal, only ``file:///<existing folder>`` resource URIs work, a Discard sets
fmi2Terminated, and the host must be a Python process or preload libpython (docs/interoperability.md).
"""
from __future__ import annotations

import ctypes
import sys
from pathlib import Path

SUPPORTED = "0.7.0"
"""The pythonfmu version these workarounds are made for (pyproject.toml pins it)."""

ENTRY_INIT = '''
    def __init__(self, **kwargs):
        # Keep this method (fmiglue.pythonfmu070, defect 2): pythonfmu 0.7.0's loader re-executes this
        # module at every fmi2Instantiate and releases one reference to the module's globals it does not
        # own, before the instance is made; this function's reference keeps the globals alive until the
        # instance takes its own (keep_entry_module_globals).
        super().__init__(**kwargs)
'''
"""The ``__init__`` an FMU's entry-module class must have (defect 2)."""


def check_version(version: str | None = None) -> None:
    """RuntimeError unless pythonfmu (``version``, default: the imported one) is :data:`SUPPORTED`."""
    if version is None:
        import pythonfmu
        version = pythonfmu.__version__
    if version != SUPPORTED:
        raise RuntimeError(f"pythonfmu {version} is installed, but the FMU's workarounds of pythonfmu's defects"
                           f" (fmiglue.pythonfmu070) are made for pythonfmu {SUPPORTED} exactly: install it with"
                           f" `pip install pythonfmu=={SUPPORTED}`")


def _take_reference(obj) -> None:
    """``Py_IncRef(obj)``: one reference that pythonfmu's C++ side releases without owning it."""
    incref = ctypes.pythonapi.Py_IncRef
    incref.argtypes = [ctypes.py_object]
    incref(obj)


def balance_release(slave) -> None:
    """Defect 1: take the one reference of the slave class, the instance and its log queue that
    pythonfmu releases (without forgetting the pointers) when an exception leaves an FMI call."""
    for obj in (type(slave), slave, slave.log_queue):
        _take_reference(obj)


def keep_entry_module_globals(resources: str | None) -> None:
    """Defect 2: take one reference to the ``__dict__`` of the FMU's entry module, for this instance.

    The loader imports the entry module named in ``resources/slavemodule.txt`` at every
    fmi2Instantiate and drops one reference to its globals that it never owned, so the count falls one
    further below the number of the dict's referrers each time (a dict freed while still referred to).
    One reference taken here per instance balances it exactly (nothing leaks). Called first thing in
    the instance's construction; without ``resources`` (not loaded by pythonfmu) it does nothing.
    """
    if not resources:
        return
    try:
        name = (Path(resources) / "slavemodule.txt").read_text().strip()
    except OSError:
        return
    module = sys.modules.get(name)
    if module is not None:
        _take_reference(vars(module))
