"""Serialized FMU states (issue 15, part 4): saved in one host process and restored in another, the run
continues bit for bit; bytes that are not such a state (cut, changed, of another format version, build
or FMI version) are refused with fmi2Error and a message, and the instance goes on unharmed."""

from __future__ import annotations

import hashlib
import json
import subprocess
import sys
from pathlib import Path

import pytest
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException

from fmu.state_bytes import _HEADER, STATE_MAGIC

HOST = Path(__file__).with_name("state_host.py")
HANGING = {"load_start": "hanging", "base_motion": "paper_eq38"}
FMI2_ERROR = 3


def host(version: int, unzipped: str, mode: str, state: Path, out: Path) -> dict:
    run = subprocess.run([sys.executable, str(HOST), str(version), unzipped, mode, str(state), str(out)],
                         capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr[-3000:]
    return json.loads(out.read_text())


def continues_bit_for_bit(version: int, unzipped: str, tmp_path: Path) -> bytes:
    """Save in one process, restore in another: the restored run's outputs equal the uninterrupted run's."""
    state = tmp_path / "state.bin"
    uninterrupted = host(version, unzipped, "save", state, tmp_path / "a.json")["rows"]
    restored = host(version, unzipped, "restore", state, tmp_path / "b.json")["rows"]
    assert restored == uninterrupted  # every output of every step, exactly (JSON keeps every double's bits)
    assert uninterrupted[0]["load_on_deck"] and not uninterrupted[-1]["load_on_deck"]  # lift-off after the save
    return state.read_bytes()


def test_model_description_says_the_state_serializes(fmu_path):
    assert read_model_description(str(fmu_path)).coSimulation.canSerializeFMUstate


def test_a_state_saved_in_one_process_continues_bit_for_bit_in_another(unzipped_fmu, tmp_path):
    data = continues_bit_for_bit(2, unzipped_fmu, tmp_path)
    assert data.startswith(STATE_MAGIC)


def _resealed(data: bytes, header: bytes | None = None, body: bytes | None = None) -> bytes:
    """``data`` with another header or body and a checksum that fits: what only a deliberate edit makes."""
    start = _HEADER.size + 32
    body = data[start:] if body is None else body
    magic, version, fmi, machine, _ = _HEADER.unpack_from(data if header is None else header)
    header = _HEADER.pack(magic, version, fmi, machine, len(body))
    return header + hashlib.sha256(header + body).digest() + body


def _variants(data: bytes) -> dict[str, tuple[bytes, str]]:
    """Bytes that are not this FMU's state, each with what the refusal must say."""
    start = _HEADER.size + 32
    magic, version, fmi, machine, length = _HEADER.unpack_from(data)
    body = json.loads(data[start:])
    flipped = bytearray(data)
    flipped[(start + len(data)) // 2] ^= 0x04  # one bit of the body
    other_build = json.dumps({**body, "build": "crane_core_000000000000"}).encode()
    no_y = json.dumps({**body, "state": {**body["state"], "sim": {**body["state"]["sim"], "y": "?"}}}).encode()
    return {
        "empty": (b"", "fewer than"),
        "cut": (data[:-10], "cut or padded"),
        "padded": (data + b"\0", "cut or padded"),
        "bit flipped": (bytes(flipped), "checksum"),
        "magic": (b"XXXXXXXX" + data[8:], "magic"),
        "version": (_resealed(data, _HEADER.pack(magic, version + 1, fmi, machine, length)), "format version"),
        "fmi version": (_resealed(data, _HEADER.pack(magic, version, 5 - fmi, machine, length)), "saved by the FMI"),
        "build": (_resealed(data, body=other_build), "build"),
        "values": (_resealed(data, body=no_y), "sim.y"),
        "machine": (_resealed(data, _HEADER.pack(magic, version, fmi, 64, length)), "saved in no state"),
    }


def test_bytes_that_do_not_fit_are_refused_with_an_error_and_change_nothing(driver):
    d = driver(**HANGING)
    d.initialize()
    for _ in range(10):
        d.set(hoist_speed_cmd=0.3)
        d.step(0.01)
    state = d.fmu.getFMUstate()
    data = d.fmu.serializeFMUstate(state)
    d.fmu.freeFMUstate(state)
    before = d.read()
    for name, (bad, reason) in _variants(data).items():
        d.messages.clear()
        with pytest.raises(FMICallException) as info:
            d.fmu.deSerializeFMUstate(bad)
        assert info.value.status == FMI2_ERROR, name  # never fmi2Fatal: the instance is not lost
        errors = [m for status, m in d.messages if status == FMI2_ERROR]
        assert len(errors) == 1 and reason in errors[0] and "fmi2DeSerializeFMUstate" in errors[0], (name, errors)
        assert d.read() == before, name
    restored = d.fmu.deSerializeFMUstate(data)  # the good bytes still restore, in the same instance
    d.step(0.01)
    after_step = d.read()
    d.fmu.setFMUstate(restored)
    d.t -= 0.01
    d.step(0.01)
    assert d.read() == after_step
    d.fmu.freeFMUstate(restored)


def test_a_state_of_an_instance_with_other_parameters_is_refused_on_setting(driver):
    a, b = driver("a", **HANGING), driver("b", **{**HANGING, "load_mass": 5000.0})
    a.initialize()
    b.initialize()
    data = a.fmu.serializeFMUstate(a.fmu.getFMUstate())
    state = b.fmu.deSerializeFMUstate(data)  # the bytes are this FMU's: they deserialize
    with pytest.raises(FMICallException) as info:
        b.fmu.setFMUstate(state)  # but the instance is another crane
    assert info.value.status == FMI2_ERROR
    assert any("load_mass" in m for _, m in b.messages)
    b.fmu.freeFMUstate(state)
    b.step(0.01)


def test_a_serialize_buffer_of_the_wrong_size_is_refused(driver):
    import ctypes

    d = driver(**HANGING)
    d.initialize()
    state = d.fmu.getFMUstate()
    size = ctypes.c_size_t()
    d.fmu.fmi2SerializedFMUstateSize(d.fmu.component, state, ctypes.byref(size))
    small = ctypes.create_string_buffer(size.value - 1)
    with pytest.raises(FMICallException) as info:
        d.fmu.fmi2SerializeFMUstate(d.fmu.component, state, small, ctypes.c_size_t(size.value - 1))
    assert info.value.status == FMI2_ERROR
    assert any("the state takes" in m for _, m in d.messages)
    d.fmu.freeFMUstate(state)
