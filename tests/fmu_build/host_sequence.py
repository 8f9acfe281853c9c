"""Run call sequences on SBGMesh.fmu in this (fresh) process and print what the host saw, as JSON.

``python host_sequence.py UNZIPDIR CASES_JSON``: ``CASES_JSON`` maps a case name
to a sequence, each run on a new instance; a sequence is
``{"values": {...start values...}, "actions": [[kind, ...], ...]}`` with the
actions ``["set", name, value]``, ``["step", h]``, ``["raw", "setReal"|"getReal", vr]``
(an FMI call by value reference). Printed: the init status and failed call, each
action's status, the FMU's Error messages, its ``refusal`` output, whether
fmi2Terminated is set and whether every output is finite. The tests run it in a
subprocess, so that a crash fails one test instead of killing the suite.
"""
import json
import math
import sys

from sbg_fmi.driver import Driver


def run(unzipdir: str, sequence: dict) -> dict:
    d = Driver(unzipdir, sequence.get("values"))
    report = {"init_status": d.init_status, "failed_call": d.failed_call, "statuses": []}
    for kind, *args in sequence.get("actions", []):
        if kind == "set":
            status = d.set(**{args[0]: args[1]})
        elif kind == "step":
            status = d.do_step(args[0])
        else:
            function = getattr(d.fmu, args[0])
            status = d._call(function, [args[1]], [1.0]) if args[0].startswith("set") else d._call(function, [args[1]])
        report["statuses"].append(status)
    outputs = d.get(*[n for n, v in d.variables.items() if v.causality == "output" and v.type == "Real"])
    report.update(errors=d.errors(), refusal=d.refusal(), terminated=d.terminated(),
                  outputs_finite=all(math.isfinite(v) for v in outputs.values()),
                  fatal=[m for s, _, m in d.messages if s == "Fatal"],
                  warnings=[m for s, _, m in d.messages if s == "Warning"])
    d.free()
    return report


if __name__ == "__main__":
    cases = json.loads(sys.argv[2])
    print(json.dumps({name: run(sys.argv[1], sequence) for name, sequence in cases.items()}), flush=True)
