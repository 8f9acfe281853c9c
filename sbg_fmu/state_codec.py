"""Byte encoding of the FMU slave's state (fmi2SerializeFMUstate / fmi2DeSerializeFMUstate).

A state is a plain dict (see :class:`sbg_fmu.slave.SBGMesh`): ``values`` (every
FMI variable by name), ``explicit`` (names of the parameters the master set),
``init_error`` (the initialization failure message or ``None``), ``model`` (the :meth:`sbg_fmu.Model.get_state` vector, or
``None`` before initialisation), ``time`` (the communication time [s]) and
``last`` (the :class:`sbg_fmu.StepStatistics` fields of the last step, or ``None``).

Format: the magic ``b"SBGMESH-STATE"``, a format version byte, then UTF-8 JSON.
Floats are written with ``repr`` (shortest round-trip form), so decoding gives
bit-identical numbers; non-finite floats are refused, since a state holding one
could not continue a simulation.
"""
from __future__ import annotations

import json
import math

MAGIC = b"SBGMESH-STATE"
VERSION = 2
KEYS = ("values", "explicit", "model", "time", "last", "init_error")


def encode(state: dict) -> bytes:
    """Bytes of a slave state dict; ValueError if it holds a non-finite number."""
    body = {key: state[key] for key in KEYS}
    if body["model"] is not None:
        body["model"] = [float(x) for x in body["model"]]
    try:
        text = json.dumps(body, allow_nan=False, separators=(",", ":"))
    except ValueError as exc:
        raise ValueError(f"FMU state holds a non-finite number and cannot be serialized ({exc})") from None
    return MAGIC + bytes([VERSION]) + text.encode("utf-8")


def decode(data: bytes) -> dict:
    """The state dict of :func:`encode` bytes; ValueError naming what is wrong."""
    data = bytes(data)
    if not data.startswith(MAGIC) or len(data) <= len(MAGIC):
        raise ValueError("serialized FMU state is not an SBGMesh state (bad magic)")
    version = data[len(MAGIC)]
    if version != VERSION:
        raise ValueError(f"serialized FMU state has format version {version}, this FMU reads {VERSION}")
    try:
        state = json.loads(data[len(MAGIC) + 1:].decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ValueError(f"serialized FMU state is corrupt ({exc})") from None
    missing = [key for key in KEYS if key not in state]
    if missing:
        raise ValueError(f"serialized FMU state lacks {missing}")
    if not (isinstance(state["time"], (int, float)) and math.isfinite(state["time"])):
        raise ValueError(f"serialized FMU state has a bad `time` {state['time']!r}")
    return state
