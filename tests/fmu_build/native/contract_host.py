"""A host that runs one hostile call sequence on an FMU in this (fresh) process and prints what it saw.

``python contract_host.py UNZIPDIR CASE PARAMS_JSON`` runs :data:`CASES` ``[CASE]`` with
``PARAMS_JSON`` (keyword arguments) on the extracted FMU in ``UNZIPDIR`` (FMI 2.0 or 3.0
co-simulation, read from its model description) and prints the report as one JSON line. The
tests run it in a subprocess, so that a crash fails one test instead of killing the suite, and
they assert on the report; this file only drives the FMU and records statuses, messages and
output values. Statuses are the FMI numbers, equal in FMI 2.0 and 3.0: 0 OK, 1 Warning, 2 Discard,
3 Error, 4 Fatal.
"""
from __future__ import annotations

import ctypes
import json
import math
import os
import sys
import threading

from fmpy import read_model_description
from fmpy.fmi1 import FMICallException

OUTPUTS = ("DTE", "DTE_bar", "DTE_dot", "DMT", "mesh_phase", "pinion_speed", "pinion_angle", "gear_speed",
           "gear_angle", "step_rms_DTE_bar")
"""Outputs compared between an instance and its twin."""
STEP = 1e-4
"""The communication step [s] of the cases (4.7 mesh periods at the default speed)."""
TYPES = {"Real": "Real", "Float64": "Real", "Integer": "Integer", "Int32": "Integer", "String": "String",
         "Boolean": "Boolean", "Enumeration": "Integer"}


def _status(function, *args) -> int:
    """The FMI status of a call through fmpy (which raises on Discard and worse)."""
    try:
        function(*args)
    except FMICallException as exc:
        return exc.status
    return 0


class Host:
    """One FMU library loaded through fmpy's low-level classes, with raw instantiation.

    ``messages`` collects (status, message) of every instance made from it (FMI 2.0: the
    message as passed, pythonfmu and the native FMU pass it preformatted).
    """

    def __init__(self, unzipdir: str):
        self.unzipdir = unzipdir
        self.md = md = read_model_description(unzipdir)
        self.fmi3 = md.fmiVersion.startswith("3")
        self.vars = {v.name: v for v in md.modelVariables}
        self.messages: list[tuple[int, str]] = []
        kwargs = dict(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier=md.coSimulation.modelIdentifier,
                      instanceName="contract")
        if self.fmi3:
            from fmpy.fmi3 import FMU3Slave, fmi3LogMessageCallback
            self.fmu = FMU3Slave(**kwargs)
            self._logger = fmi3LogMessageCallback(self._log3)
        else:
            from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE
            from fmpy.fmi2 import fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE
            from fmpy import calloc, free
            self.fmu = FMU2Slave(**kwargs)
            self._callbacks = fmi2CallbackFunctions()
            self._callbacks.logger = fmi2CallbackLoggerTYPE(self._log2)
            self._callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
            self._callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)

    def _log2(self, env, instance, status, category, message):
        self.messages.append((status, (message or b"").decode(errors="replace")))

    def _log3(self, env, status, category, message):
        self.messages.append((status, (message or b"").decode(errors="replace")))

    def default_resource(self) -> str:
        """What fmpy passes: ``file:///...`` (FMI 2.0) or the folder path with a trailing slash (FMI 3.0)."""
        import pathlib
        folder = pathlib.Path(self.unzipdir, "resources")
        return str(folder) + os.sep if self.fmi3 else folder.as_uri()

    def instantiate(self, resource: str | None = None, token: str | None = None, model_exchange: bool = False):
        """A new :class:`Instance`, or None where the FMU returned NULL."""
        resource = self.default_resource() if resource is None else resource
        token = (self.md.guid if token is None else token).encode()
        if self.fmi3:
            if model_exchange:
                return self._instantiate_model_exchange3(token, resource)
            from fmpy.fmi3 import fmi3Boolean, fmi3InstanceEnvironment, fmi3IntermediateUpdateCallback
            from fmpy.fmi3 import fmi3ValueReference
            component = self.fmu.fmi3InstantiateCoSimulation(
                b"contract", token, resource.encode(), fmi3Boolean(False), fmi3Boolean(True), fmi3Boolean(False),
                fmi3Boolean(False), (fmi3ValueReference * 0)(), 0, fmi3InstanceEnvironment(), self._logger,
                fmi3IntermediateUpdateCallback())
        else:
            from fmpy.fmi2 import fmi2CoSimulation, fmi2ModelExchange
            kind = fmi2ModelExchange if model_exchange else fmi2CoSimulation
            component = self.fmu.fmi2Instantiate(b"contract", kind, token, resource.encode(),
                                                 ctypes.byref(self._callbacks), 0, 1)
        return Instance(self, component) if component else None

    def _instantiate_model_exchange3(self, token: bytes, resource: str):
        """fmi3InstantiateModelExchange, called by symbol (fmpy binds it only for FMU3Model); None if
        it returns NULL; the string "not exported" if the library has no such function."""
        from fmpy.fmi3 import fmi3LogMessageCallback
        library = self.fmu.dll
        if not hasattr(library, "fmi3InstantiateModelExchange"):
            return "not exported"
        function = library.fmi3InstantiateModelExchange
        function.restype = ctypes.c_void_p
        function.argtypes = [ctypes.c_char_p, ctypes.c_char_p, ctypes.c_char_p, ctypes.c_bool, ctypes.c_bool,
                             ctypes.c_void_p, fmi3LogMessageCallback]
        component = function(b"contract", token, resource.encode(), False, True, None, self._logger)
        return "instance" if component else None


class Instance:
    """One FMU instance: typed set/get by name, steps and state calls that return FMI statuses."""

    def __init__(self, host: Host, component):
        self.host, self.fmu = host, host.fmu
        self.fmu.component = component
        self.component = component
        self.time = 0.0
        self.terminate_simulation = False

    def _use(self):
        self.fmu.component = self.component
        return self.fmu

    def enter(self) -> int:
        """(FMI 2.0: set up the experiment and) enter initialization mode at t = 0."""
        fmu = self._use()
        if self.host.fmi3:
            return _status(fmu.enterInitializationMode, None, 0.0)
        return _status(fmu.setupExperiment, None, 0.0) or _status(fmu.enterInitializationMode)

    def exit(self) -> int:
        return _status(self._use().exitInitializationMode)

    def initialize(self, values: dict | None = None) -> tuple[int, str | None]:
        """Enter initialization, set ``values`` (stops at the first non-OK), exit; (status, failed call)."""
        status = self.enter()
        if status:
            return status, "enterInitializationMode"
        for name, value in (values or {}).items():
            status = self.set(name, value)
            if status:
                return status, f"set({name})"
        status = self.exit()
        return status, "exitInitializationMode" if status else None

    def _typed(self, name_or_vr, kind):
        if isinstance(name_or_vr, int):
            return name_or_vr, kind
        var = self.host.vars[name_or_vr]
        return var.valueReference, TYPES[var.type]

    def set(self, name_or_vr, value, kind: str = "Real") -> int:
        vr, kind = self._typed(name_or_vr, kind)
        fmu = self._use()
        if kind == "String":
            return _status(fmu.setString, [vr], [value])
        setter = {"Real": "setFloat64", "Integer": "setInt32", "Boolean": "setBoolean"}[kind] if self.host.fmi3 \
            else {"Real": "setReal", "Integer": "setInteger", "Boolean": "setBoolean"}[kind]
        return _status(getattr(fmu, setter), [vr], [value])

    def get(self, names=OUTPUTS) -> dict:
        fmu = self._use()
        getter = fmu.getFloat64 if self.host.fmi3 else fmu.getReal
        return dict(zip(names, getter([self.host.vars[n].valueReference for n in names])))

    def get_status(self, name_or_vr, kind: str = "Real") -> int:
        vr, kind = self._typed(name_or_vr, kind)
        getter = {"Real": "getFloat64" if self.host.fmi3 else "getReal",
                  "Integer": "getInt32" if self.host.fmi3 else "getInteger"}[kind]
        return _status(getattr(self._use(), getter), [vr])

    def step(self, h: float = STEP) -> int:
        """One doStep from the instance's time; the time advances on OK."""
        fmu = self._use()
        try:
            result = fmu.doStep(self.time, h)
        except FMICallException as exc:
            return exc.status
        if self.host.fmi3:
            self.terminate_simulation = bool(result[1])
        self.time += h
        return 0

    def terminated(self):
        """FMI 2.0: (status, value) of fmi2GetBooleanStatus(fmi2Terminated); FMI 3.0: (0, the last
        doStep's terminateSimulation)."""
        if self.host.fmi3:
            return 0, self.terminate_simulation
        from fmpy.fmi2 import fmi2Boolean, fmi2Terminated
        value = fmi2Boolean()
        fmu = self._use()
        try:
            fmu.fmi2GetBooleanStatus(fmu.component, fmi2Terminated, ctypes.byref(value))
        except FMICallException as exc:
            return exc.status, None
        return 0, bool(value.value)

    def deserialize(self, data: bytes) -> int:
        """De-serialize ``data`` and set it as the instance's state; the first non-OK status."""
        fmu = self._use()
        try:
            if self.host.fmi3:
                state = fmu.deserializeFMUState(data)
                fmu.setFMUState(state)
            else:
                state = fmu.deSerializeFMUstate(data)
                fmu.setFMUstate(state)
        except FMICallException as exc:
            return exc.status
        return 0

    def serialize(self) -> bytes:
        fmu = self._use()
        if self.host.fmi3:
            state = fmu.getFMUState()
            data = fmu.serializeFMUState(state)
            fmu.freeFMUState(state)
        else:
            state = fmu.getFMUstate()
            data = fmu.serializeFMUstate(state)
            fmu.freeFMUstate(state)
        return bytes(data)

    def free(self) -> int:
        fmu = self._use()
        status = _status(fmu.terminate)
        (fmu.fmi3FreeInstance if self.host.fmi3 else fmu.fmi2FreeInstance)(self.component)
        return status


def _run(host: Host, values: dict | None, actions: list) -> dict:
    """A clean instance: initialize with ``values``, then ``actions`` ([kind, *args]: "step" h, "set"
    name value); its statuses and outputs. The twin against which a hostile run is compared."""
    inst = host.instantiate()
    init, _ = inst.initialize(values)
    statuses = [inst.step(a[1]) if a[0] == "step" else inst.set(a[1], a[2]) for a in actions]
    out = inst.get()
    inst.free()
    return {"init": init, "statuses": statuses, "outputs": out}


def case_resource(host: Host, resource: str) -> dict:
    """Instantiate with ``resource`` as the resource location, initialize, 3 steps; and a twin with
    fmpy's resource location."""
    inst = host.instantiate(resource=resource)
    report = {"instance": inst is not None}
    if inst is not None:
        init, _ = inst.initialize()
        report.update(init=init, statuses=[inst.step() for _ in range(3)], outputs=inst.get())
        inst.free()
    report["messages"] = list(host.messages)
    report["twin"] = _run(host, None, [["step", STEP]] * 3)
    return report


def case_refused_instantiation(host: Host, resource: str | None = None, token: str | None = None,
                               model_exchange: bool = False) -> dict:
    """An instantiation that must be refused; then a correct one in the same library must work."""
    result = host.instantiate(resource=resource, token=token, model_exchange=model_exchange)
    refused = result is None or result == "not exported"
    report = {"refused": refused, "not_exported": result == "not exported", "messages": list(host.messages)}
    if isinstance(result, Instance):
        result.free()
    report["after"] = _run(host, None, [["step", STEP]])
    return report


def case_bad_value(host: Host, name: str, value, values: dict | None = None, while_stepping: bool = False) -> dict:
    """Set ``name`` = ``value`` during initialization (or after one step), record the status and the
    messages, go on (exit initialization, two steps); a twin that never saw the bad value."""
    inst = host.instantiate()
    fmu_values = dict(values or {})
    report = {}
    if while_stepping:
        report["init"], _ = inst.initialize(fmu_values)
        report["before"] = inst.step()
    else:
        report["init"] = inst.enter() or max([inst.set(n, v) for n, v in fmu_values.items()], default=0)
    mark = len(host.messages)
    report["status"] = inst.set(name, value)
    report["messages"] = host.messages[mark:]
    if not while_stepping:
        report["exit"] = inst.exit()
    report["after"] = [inst.step(), inst.step()]
    report["outputs"] = inst.get()
    report["finite"] = all(math.isfinite(v) for v in report["outputs"].values())
    inst.free()
    steps = [["step", STEP]] * (3 if while_stepping else 2)
    report["twin"] = _run(host, fmu_values, steps)
    return report


def case_discard(host: Host, values: dict, bad_step: float, warm: int = 2) -> dict:
    """``warm`` steps, then a step of ``bad_step`` the model cannot take, then one more normal step;
    outputs before and after the refused step, fmi2Terminated after it, and a twin that never tried it."""
    inst = host.instantiate()
    init, _ = inst.initialize(values)
    warm_statuses = [inst.step() for _ in range(warm)]
    before = inst.get()
    mark = len(host.messages)
    status = inst.step(bad_step)
    report = {"init": init, "warm": warm_statuses, "status": status, "before": before, "after": inst.get(),
              "messages": host.messages[mark:], "terminated": inst.terminated(),
              "refusal": _refusal(inst)}
    report["next"] = inst.step()
    report["outputs"] = inst.get()
    inst.free()
    report["twin"] = _run(host, values, [["step", STEP]] * (warm + 1))
    return report


def _refusal(inst: Instance):
    """The ``refusal`` output, None if the FMU has none."""
    var = inst.host.vars.get("refusal")
    if var is None:
        return None
    fmu = inst._use()
    return (fmu.getInt32 if inst.host.fmi3 else fmu.getInteger)([var.valueReference])[0]


def case_bad_state(host: Host, kind: str) -> dict:
    """One step, then set a broken serialized state (``kind``: "garbage" 64 bytes, "truncated" half of
    a real state, "empty"), then one more step; a twin with two steps."""
    inst = host.instantiate()
    init, _ = inst.initialize()
    inst.step()
    real = inst.serialize()
    data = {"garbage": bytes(range(7, 7 + 64)), "truncated": real[:len(real) // 2], "empty": b""}[kind]
    mark = len(host.messages)
    status = inst.deserialize(data)
    report = {"init": init, "status": status, "messages": host.messages[mark:], "next": inst.step(),
              "outputs": inst.get()}
    inst.free()
    report["twin"] = _run(host, None, [["step", STEP]] * 2)
    return report


def case_bad_calls(host: Host) -> dict:
    """After one step: set and get an unknown value reference, set an output; then one more step; a
    twin with two steps."""
    inst = host.instantiate()
    init, _ = inst.initialize()
    inst.step()
    mark = len(host.messages)
    unknown = 999_999
    report = {"init": init, "set_unknown": inst.set(unknown, 1.0), "get_unknown": inst.get_status(unknown),
              "set_output": inst.set("DTE", 1.0)}
    report.update(messages=host.messages[mark:], next=inst.step(), outputs=inst.get())
    inst.free()
    report["twin"] = _run(host, None, [["step", STEP]] * 2)
    return report


def _trajectory(inst: Instance, steps: int, h: float) -> list:
    rows = []
    for _ in range(steps):
        status = inst.step(h)
        rows.append([status, *inst.get().values()])
    return rows


def case_threads(host: Host, configs: list, steps: int, h: float = STEP) -> dict:
    """One instance per configuration (start values), each stepped in its own thread at the same
    time, then each again alone; both trajectories (status and outputs after every step)."""
    hosts = [host] + [Host(host.unzipdir) for _ in configs[1:]]  # one fmpy object per thread, one library
    instances = [h_.instantiate() for h_ in hosts]
    inits = [inst.initialize(values)[0] for inst, values in zip(instances, configs)]
    concurrent = [None] * len(configs)

    def run(i):
        concurrent[i] = _trajectory(instances[i], steps, h)

    threads = [threading.Thread(target=run, args=(i,)) for i in range(len(configs))]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for inst in instances:
        inst.free()
    serial = []
    for values in configs:
        inst = host.instantiate()
        inst.initialize(values)
        serial.append(_trajectory(inst, steps, h))
        inst.free()
    return {"inits": inits, "concurrent": concurrent, "serial": serial}


def _rss_kib() -> int:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") // 1024


def case_cycles(host: Host, cycles: int, warmup: int = 50) -> dict:
    """``warmup`` then ``cycles`` instantiate / initialize / step / terminate / free cycles in one
    loaded library; the resident set size [KiB] after the warm-up and after the cycles."""
    import gc

    def cycle():
        inst = host.instantiate()
        inst.initialize()
        inst.step()
        inst.free()
        host.messages.clear()

    for _ in range(warmup):
        cycle()
    gc.collect()
    before = _rss_kib()
    for _ in range(cycles):
        cycle()
    gc.collect()
    return {"rss_before_kib": before, "rss_after_kib": _rss_kib()}


CASES = {"resource": case_resource, "refused_instantiation": case_refused_instantiation,
         "bad_value": case_bad_value, "discard": case_discard, "bad_state": case_bad_state,
         "bad_calls": case_bad_calls, "threads": case_threads, "cycles": case_cycles}


if __name__ == "__main__":
    unzipdir, case, params = sys.argv[1], sys.argv[2], json.loads(sys.argv[3])
    print(json.dumps(CASES[case](Host(unzipdir), **params)), flush=True)
