"""The bytes of a serialized FMU state (fmi2SerializeFMUstate, fmi3SerializeFMUState), checked in full before use.

Owns the format both Python FMUs share: a versioned header, a SHA-256 digest and a JSON body naming the
model and the build (``pack_state``, ``unpack_state``, which refuses with ``StateFormatError`` saying
what does not fit), and the crane's state inside it (``serialize_state``, ``deserialize_state``: every
key and value checked against the signal table before anything is restored).  The vessel
(``vessel.py``) puts its own state in the same envelope.  JSON, not pickle: bytes a master hands back are
data, and unpickling runs whatever they name.  Bundled in every built FMU as
``crane_core_<hash>.fmu.state_bytes``, so a state names the build that wrote it (``core.BUILD``).
"""

from __future__ import annotations

import hashlib
import json
import struct
from typing import Any

import numpy as np

from .core import BUILD, cm, signals

# The layout:
#
# header  <8s H H I Q, little-endian: magic, format version, FMI major version, the C library's state
#         machine state when the state was saved, length of the body in bytes
# digest  32 bytes: SHA-256 of the header and the body, so that any changed or cut byte is found
# body    UTF-8 JSON: {"model", "build", "state"}; every float as Python's repr, which reads back to the
#         same double (NaN and infinities as JSON's NaN, Infinity), the arrays as lists of them
STATE_MAGIC = b"OCRSTATE"
STATE_FORMAT = 1
_HEADER = struct.Struct("<8sHHIQ")
_DIGEST_SIZE = 32
_SIM_FIELDS = ("t", "y", "inputs", "base_in", "hook_clearance", "last_step", "switches")
_ARRAYS = ("y", "inputs", "base_in")
_STATE_KEYS = frozenset(("sim", "params", "inputs", "outputs", "changed", "start_time", "spec"))


class StateFormatError(ValueError):
    """Bytes that are not a serialized state this FMU can restore."""


def pack_state(model: str, state: dict[str, Any], fmi: int, machine: int) -> bytes:
    """The bytes of a JSON-ready FMU state of ``model``: header, digest, body (the layout above)."""
    body = {"model": model, "build": BUILD, "state": state}
    data = json.dumps(body, separators=(",", ":"), sort_keys=True).encode("utf-8")
    header = _HEADER.pack(STATE_MAGIC, STATE_FORMAT, fmi, machine, len(data))
    return header + hashlib.sha256(header + data).digest() + data


def unpack_state(data: bytes, fmi: int, model: str) -> tuple[Any, int]:
    """(the JSON state, machine) of bytes of ``pack_state`` for ``model``, the envelope checked in full;
    StateFormatError saying what does not fit."""
    data = bytes(data)
    start = _HEADER.size + _DIGEST_SIZE
    if len(data) < start:
        raise StateFormatError(f"{len(data)} bytes, fewer than the {start} of the header alone")
    magic, version, saved_by, machine, length = _HEADER.unpack_from(data)
    if magic != STATE_MAGIC:
        raise StateFormatError(f"not an {model} FMU state (magic {magic!r}, expected {STATE_MAGIC!r})")
    if version != STATE_FORMAT:
        raise StateFormatError(f"format version {version}; this FMU reads version {STATE_FORMAT}")
    if saved_by != fmi:
        raise StateFormatError(f"saved by the FMI {saved_by} FMU; this one is FMI {fmi}")
    if len(data) != start + length:
        raise StateFormatError(f"{len(data)} bytes, the header announces {start + length} (cut or padded)")
    if hashlib.sha256(data[:_HEADER.size] + data[start:]).digest() != data[_HEADER.size:start]:
        raise StateFormatError("checksum mismatch: the bytes were changed after serialization")
    try:
        body = json.loads(data[start:].decode("utf-8"))
    except ValueError as exc:
        raise StateFormatError(f"unreadable body: {exc}") from exc
    if not isinstance(body, dict) or body.get("model") != model:
        raise StateFormatError(f"not a state of the {model} model")
    if body.get("build") != BUILD:
        raise StateFormatError(f"saved by FMU build {body.get('build')!r}, this FMU is build {BUILD!r} "
                               "(other code: restore it with the FMU that saved it)")
    return body.get("state"), machine


def json_number(where: str, value: Any) -> float:
    """A number of a JSON state, or StateFormatError naming ``where``."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise StateFormatError(f"{where}: not a number, got {value!r}")
    return float(value)


def serialize_state(model: str, state: dict[str, Any], fmi: int, machine: int) -> bytes:
    """The bytes of an FMU state of the crane ``model`` (a dict of ``OffshoreCrane._get_fmu_state``)."""
    sim = state["sim"]
    return pack_state(model, {
        **{k: state[k] for k in ("params", "inputs", "outputs", "start_time", "spec")},
        "changed": sorted(state["changed"]),
        "sim": None if sim is None else {
            "t": sim.t, "y": sim.y.tolist(), "inputs": sim.inputs.tolist(), "base_in": sim.base_in.tolist(),
            "hook_clearance": sim.hook_clearance, "last_step": sim.last_step, "switches": list(sim.switches)},
    }, fmi, machine)


def deserialize_state(model: str, data: bytes, fmi: int) -> tuple[dict[str, Any], int]:
    """(state, machine) from the bytes of ``serialize_state`` for ``model``; StateFormatError saying what does
    not fit."""
    raw, machine = unpack_state(data, fmi, model)
    return _state_from_json(raw), machine


def _state_from_json(raw: Any) -> dict[str, Any]:
    """The state dict of a JSON body, every key and value checked against the signal table."""
    if not isinstance(raw, dict) or set(raw) != _STATE_KEYS:
        raise StateFormatError(f"the state's keys are not {sorted(_STATE_KEYS)}")

    number = json_number

    def variables(table, key: str) -> dict[str, Any]:
        values = raw[key]
        names = [sig.name for sig in table]
        if not isinstance(values, dict) or sorted(values) != sorted(names):
            raise StateFormatError(f"`{key}`: not the FMU's {key} ({len(names)} names)")
        out = {}
        for sig in table:
            value = values[sig.name]
            if sig.kind == "string" and not isinstance(value, str):
                raise StateFormatError(f"`{key}.{sig.name}`: not a string, got {value!r}")
            if sig.kind == "bool" and not isinstance(value, bool):
                raise StateFormatError(f"`{key}.{sig.name}`: not a Boolean, got {value!r}")
            out[sig.name] = number(f"`{key}.{sig.name}`", value) if sig.kind == "real" else value
        return out

    state = {"params": variables(signals.PARAMETERS, "params"), "inputs": variables(signals.INPUTS, "inputs"),
             "outputs": variables(signals.OUTPUTS, "outputs"), "start_time": number("`start_time`", raw["start_time"])}
    changed = raw["changed"]
    if not isinstance(changed, list) or not set(changed) <= set(state["inputs"]):
        raise StateFormatError(f"`changed`: not a list of input names, got {changed!r}")
    state["changed"] = set(changed)
    if raw["spec"] is not None and not isinstance(raw["spec"], str):
        raise StateFormatError(f"`spec`: not a spec digest, got {raw['spec']!r}")
    state["spec"] = raw["spec"]
    sim = raw["sim"]
    if sim is None:
        state["sim"] = None
        return state
    if not isinstance(sim, dict) or set(sim) != set(_SIM_FIELDS):
        raise StateFormatError(f"`sim`: not a simulator state with {', '.join(_SIM_FIELDS)}")
    fields = {}
    for name in _SIM_FIELDS:
        value = sim[name]
        if name in _ARRAYS or name == "switches":
            if not isinstance(value, list):
                raise StateFormatError(f"`sim.{name}`: not a list of numbers")
            items = [number(f"`sim.{name}[{i}]`", v) for i, v in enumerate(value)]
            fields[name] = np.array(items, dtype=np.float64) if name in _ARRAYS else tuple(items)
        else:
            fields[name] = number(f"`sim.{name}`", value)
    state["sim"] = cm.SimState(**fields)  # its sizes and values are checked by Simulator.set_state
    return state
