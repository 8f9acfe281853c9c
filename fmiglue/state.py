"""Byte encoding of an FMU state (fmi2SerializeFMUstate / fmi2DeSerializeFMUstate).

Format: the slave's magic bytes, a format-version byte, then UTF-8 JSON. Floats
are written with ``repr`` (shortest round-trip form), so decoding gives
bit-identical numbers; non-finite floats are refused, since a state holding one
could not continue a simulation.
"""
from __future__ import annotations

import json
import math

VERSION = 3
KEYS = ("values", "explicit", "time", "initialized", "init_error", "model")
"""Keys of a state dict (see :meth:`fmiglue.slave.TableSlave._get_fmu_state`)."""


def encode(state: dict, magic: bytes) -> bytes:
    """Bytes of a state dict; ValueError if it holds a non-finite number."""
    body = {key: state[key] for key in KEYS}
    try:
        text = json.dumps(body, allow_nan=False, separators=(",", ":"))
    except ValueError as exc:
        raise ValueError(f"FMU state holds a non-finite number and cannot be serialized ({exc})") from None
    return magic + bytes([VERSION]) + text.encode("utf-8")


def decode(data: bytes, magic: bytes) -> dict:
    """The state dict of :func:`encode` bytes; ValueError naming what is wrong."""
    data = bytes(data)
    if not data.startswith(magic) or len(data) <= len(magic):
        raise ValueError(f"serialized FMU state is not a {magic.decode()} state (bad magic)")
    version = data[len(magic)]
    if version != VERSION:
        raise ValueError(f"serialized FMU state has format version {version}, this FMU reads {VERSION}")
    try:
        state = json.loads(data[len(magic) + 1:].decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ValueError(f"serialized FMU state is corrupt ({exc})") from None
    missing = [key for key in KEYS if key not in state]
    if missing:
        raise ValueError(f"serialized FMU state lacks {missing}")
    if not (isinstance(state["time"], (int, float)) and math.isfinite(state["time"])):
        raise ValueError(f"serialized FMU state has a bad `time` {state['time']!r}")
    return state
