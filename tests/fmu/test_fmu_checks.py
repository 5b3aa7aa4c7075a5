"""Issue 23's FMU defects, on all four FMUs (the pythonfmu FMU in FMI 2.0 and 3.0, the native FMU in
FMI 2.0 and 3.0, the vessel FMU):

- defect 6: a serialized state with a flipped bit is refused (the native FMU's states now end in a
  SHA-256 of their bytes, as the Python FMUs' carry one), and the instance is as it was;
- defect 11: a value out of the signal table's range (NaN, an infinity, +-1e308) is refused at set
  time with fmi2Error / fmi3Error and a message naming the variable, the value and the range;
- defect 12: a second fmi2FreeInstance, calls on a freed instance or on a pointer that never was one
  are refused, not a crash (a C host for the native FMU, a ctypes host for the Python FMUs).

The flips: every bit of the first 4096 bytes of a native state (the header with every parameter,
input and output) and of its checksum, and 2000 random bits of the rest (the simulation's data
block, where a flip is as detectable: the digest covers every byte); ``CRANE_FUZZ=long`` flips every
bit of a native state.  The Python FMUs' and the vessel FMU's states (a JSON body in the same kind of
envelope): 300 random bits of those positions, 10,000 with ``CRANE_FUZZ=long``.
"""

from __future__ import annotations

import hashlib
import math
import random
import statistics
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import pytest
from fmpy.fmi1 import FMICallException
from fmpy_instance import Instance
from fuzz_budget import LONG, examples, report

NATIVE_DIR = Path(__file__).resolve().parents[2] / "fmu" / "native"
HERE = Path(__file__).resolve().parent
ERROR = 3
HEADER_BYTES = 4096  # every bit of the first bytes of a state: the native header (2.3 kB) and more
BAD_VALUES = [math.nan, math.inf, -math.inf, 1e308, -1e308]


FMUS = ["python2", "python3", "native2", "native3", "vessel"]
# a settable input and a parameter of each model, with a value in range
CRANE = {"input": ("hoist_speed_cmd", 0.3), "parameter": ("load_mass", 5000.0), "start": {"load_start": "hanging"}}
VESSEL = {"input": ("base_force_local_z", -1.0e5), "parameter": ("hs", 1.5), "start": {}}


def model(name: str) -> dict:
    return VESSEL if name == "vessel" else CRANE


# --- defect 6: corrupted serialized states


def test_the_c_sha256_is_hashlib_s(tmp_path):
    """fmu/native/sha256.h against Python's hashlib: the FIPS 180-4 vectors and random strings of
    every length around the block boundaries and a 1 MB one."""
    program = tmp_path / "sha.c"
    program.write_text('#include <stdio.h>\n#include <stdlib.h>\n#include "sha256.h"\n'
                       "int main(void){size_t cap=1<<21,n=0;unsigned char*b=malloc(cap);int c;"
                       "while((c=getchar())!=EOF){if(n==cap){cap*=2;b=realloc(b,cap);}b[n++]=(unsigned char)c;}"
                       "unsigned char o[32];sha256(b,n,o);for(int i=0;i<32;i++)printf(\"%02x\",o[i]);return 0;}\n")
    exe = tmp_path / "sha"
    subprocess.run(["cc", "-O2", "-Wall", "-Wextra", "-Werror", f"-I{NATIVE_DIR}", "-o", str(exe), str(program)],
                   check=True, capture_output=True, timeout=120)
    rng = random.Random(23)
    cases = [b"", b"abc", b"abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq", b"a" * 1_000_000,
             *(rng.randbytes(n) for n in (*range(50, 70), *range(110, 135), 1000, 4097))]
    for data in cases:
        run = subprocess.run([str(exe)], input=data, capture_output=True, timeout=60, check=True)
        assert run.stdout.decode() == hashlib.sha256(data).hexdigest(), len(data)
    assert hashlib.sha256(b"abc").hexdigest().startswith("ba7816bf")  # FIPS 180-4's vector, as a sanity check


def _flip_positions(size: int, n_random: int, rng: random.Random) -> list[int]:
    """Bit positions: every bit of the first HEADER_BYTES bytes and of the last 32 (the checksum of a
    native state), and n_random bits of the rest."""
    head = min(size, HEADER_BYTES)
    positions = list(range(8 * head)) + list(range(8 * max(head, size - 32), 8 * size))
    rest = range(8 * head, 8 * max(head, size - 32))
    if len(rest):
        positions += rng.sample(rest, min(n_random, len(rest)))
    return positions


@pytest.mark.parametrize("name", FMUS)
def test_defect6_every_flipped_bit_of_a_serialized_state_is_refused(unzipped, name):
    fmu = Instance(unzipped(name))
    try:
        fmu.initialize(**model(name)["start"])
        for k in range(5):
            fmu.step(k * 0.01, 0.01)
        good = fmu.save()
        before = fmu.read()
        rng = random.Random(6)
        # every flip is refused by the envelope's check (header, length, SHA-256) before any JSON is parsed:
        # tens of microseconds a flip (the native FMU's in C, the Python FMUs' in fmu/state_bytes.py)
        # every single-bit flip of the Python FMUs' small states (2-3 kB), and with CRANE_FUZZ=long of the
        # native ones (105,328 for 13,166 bytes); else the native ones' header, checksum and a sample
        if LONG or not name.startswith("native"):
            positions = list(range(8 * len(good)))
        else:
            positions = _flip_positions(len(good), examples(2000, long=10_000), rng)
        accepted, seconds = [], []
        for bit in positions:
            data = bytearray(good)
            data[bit // 8] ^= 1 << (bit % 8)
            fmu.messages.clear()
            start = time.perf_counter()
            try:
                fmu.restore(bytes(data))
            except FMICallException as exc:
                seconds.append(time.perf_counter() - start)
                assert exc.status == ERROR, (bit, exc.status)
                assert fmu.messages and fmu.messages[-1][0] == ERROR, bit  # with a message
            else:
                accepted.append(bit)
        assert accepted == [], f"{len(accepted)} of {len(positions)} flipped states accepted"
        # a refusal is the envelope's check (tens of microseconds through FMPy, C and the bridge): a host
        # may probe states, so a refused one must not cost what a restore or a step does
        median = statistics.median(seconds)
        assert median < 0.005, f"a refused restore takes {median * 1e3:.2f} ms (median of {len(seconds)})"
        assert fmu.read() == before  # the instance is as it was
        if name.startswith("native"):
            assert "SHA-256 checksum does not match" in fmu.messages[-1][1]
        fmu.restore(good)  # and the good bytes are still taken
        fmu.step(0.05, 0.01)
        print(f"{name}: {len(positions)} flips of a {len(good)}-byte state, all refused, "
              f"{median * 1e6:.0f} us each (median; max {max(seconds) * 1e6:.0f} us)")
        report(f"state-byte flips: {name}", flips=len(positions), refused=len(positions) - len(accepted),
               accepted=len(accepted), state_bytes=len(good), refused_median_us=round(median * 1e6, 1),
               refused_max_us=round(max(seconds) * 1e6, 1))
    finally:
        fmu.close()


def test_defect6_native_state_carries_its_sha256(native):
    fmu = Instance(native["root"])
    try:
        fmu.initialize(**CRANE["start"])
        data = fmu.save()
        assert data[-32:] == hashlib.sha256(data[:-32]).digest()
        assert data.startswith(b"OCNSTAT2")
        for cut in (data[:-1], data[:40], data + b"\0", b""):
            with pytest.raises(FMICallException):
                fmu.restore(cut)
    finally:
        fmu.close()


# --- defect 11: values checked at set time


@pytest.mark.parametrize("name", FMUS)
@pytest.mark.parametrize("value", BAD_VALUES, ids=["nan", "inf", "-inf", "1e308", "-1e308"])
def test_defect11_a_value_out_of_range_is_refused_at_set_time(unzipped, name, value):
    m = model(name)
    fmu = Instance(unzipped(name))
    try:
        fmu.enter(**m["start"])
        parameter, good = m["parameter"]
        fmu.set_real(parameter, good)
        with pytest.raises(FMICallException) as info:
            fmu.set_real(parameter, value)
        assert info.value.status == ERROR
        text = fmu.messages[-1][1]
        assert f"`{parameter}`" in text and "out of range" in text and "expected a finite number from" in text, text
        assert fmu.get_real(parameter) == good  # left as it was
        fmu.fmu.exitInitializationMode()  # and initialization goes on with it
        variable, good = m["input"]
        fmu.set_real(variable, good)
        fmu.step(0.0, 0.01)
        before = fmu.read()
        with pytest.raises(FMICallException) as info:
            fmu.set_real(variable, value)
        assert info.value.status == ERROR
        assert f"`{variable}`" in fmu.messages[-1][1]
        assert fmu.get_real(variable) == good
        assert fmu.read() == before
        fmu.step(0.01, 0.01)  # the step takes the value held, not the refused one
    finally:
        fmu.close()


@pytest.mark.parametrize("value", ["nan", "inf", "-inf", "1e308", "-1e308", "-5"])
def test_defect11_native_set_real_refuses_in_the_c_master(native, value):
    vr = native["vr"]["load_mass"]
    run = subprocess.run([str(native["master"]), str(native["so"]), (native["root"] / "resources").as_uri(),
                          native["guid"], "0.1", "0.01", "--set", f"{vr}={value}"],
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 6 and f"set_status 3 vr {vr}" in run.stdout, run.stdout + run.stderr
    assert "fmi2SetReal refused: `load_mass`: out of range, got" in run.stderr
    assert "expected a finite number from 1 to 1e+06 (kg); `load_mass` keeps 10000" in run.stderr


# --- defect 12: freed and foreign instances


def test_defect12_native_second_free_and_step_after_free_do_not_crash(native, tmp_path):
    exe = tmp_path / "freed_instance_host"
    subprocess.run(["cc", "-O2", "-Wall", "-Werror", "-o", str(exe), str(HERE / "freed_instance_host.c"), "-ldl"],
                   check=True, capture_output=True, timeout=120)
    run = subprocess.run([str(exe), str(native["so"]), (native["root"] / "resources").as_uri(), native["guid"]],
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stdout + run.stderr
    lines = dict(line.split(" ", 1) for line in run.stdout.splitlines() if " " in line)
    assert lines["step"] == "0"
    for call in ("step_after_free", "set_after_free", "terminate_after_free", "step_foreign", "step_foreign_ones",
                 "new_setup"):
        assert lines[call] == ("0" if call == "new_setup" else "3"), (call, run.stdout)
    assert run.stdout.rstrip().endswith("survived")
    assert "fmi2FreeInstance refused: the instance was freed" in run.stderr  # logged: its logger is known
    assert "fmi2DoStep refused: the instance was freed" in run.stderr


FREED_PYTHON_HOST = r"""
import ctypes, sys
from fmpy import read_model_description
d, version = sys.argv[1], int(sys.argv[2])
md = read_model_description(d)
if version == 2:
    from fmpy.fmi2 import FMU2Slave as Slave
else:
    from fmpy.fmi3 import FMU3Slave as Slave
s = Slave(guid=md.guid, unzipDirectory=d, modelIdentifier=md.coSimulation.modelIdentifier, instanceName="freed")
s.instantiate()
lib, c = s.dll, s.component
free = getattr(lib, f"fmi{version}FreeInstance")
free.argtypes, free.restype = [ctypes.c_void_p], None
step = getattr(lib, f"fmi{version}DoStep")
step.restype = ctypes.c_int
terminate = getattr(lib, f"fmi{version}Terminate")
terminate.argtypes, terminate.restype = [ctypes.c_void_p], ctypes.c_int
free(c)
free(c)
print("second_free done", flush=True)
if version == 2:
    step.argtypes = [ctypes.c_void_p, ctypes.c_double, ctypes.c_double, ctypes.c_int]
    print("step_after_free", step(c, 0.0, 0.01, 1))
else:
    b = ctypes.c_bool()
    d_ = ctypes.c_double()
    step.argtypes = [ctypes.c_void_p, ctypes.c_double, ctypes.c_double, ctypes.c_bool] + [ctypes.c_void_p] * 4
    print("step_after_free", step(c, 0.0, 0.01, True, ctypes.byref(b), ctypes.byref(b), ctypes.byref(b),
                                  ctypes.byref(d_)))
print("terminate_after_free", terminate(c))
foreign = ctypes.create_string_buffer(65536)
print("terminate_foreign", terminate(ctypes.addressof(foreign)))
free(ctypes.addressof(foreign))
print("survived")
"""


@pytest.mark.parametrize("name", ["python2", "python3", "native3", "vessel"])
def test_defect12_second_free_and_calls_after_free_do_not_crash(unzipped, name):
    version = 3 if name.endswith("3") else 2
    run = subprocess.run([sys.executable, "-c", FREED_PYTHON_HOST, unzipped(name), str(version)],
                         capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stdout[-2000:] + run.stderr[-3000:]
    out = run.stdout.split("\n")
    assert "step_after_free 3" in out and "terminate_after_free 3" in out and "terminate_foreign 3" in out, run.stdout
    assert out[-2] == "survived" or run.stdout.rstrip().endswith("survived")


def test_the_native_fmu_ships_its_checksum_and_guard_sources(native):
    names = zipfile.ZipFile(native["fmu"]).namelist()
    assert "sources/sha256.h" in names and "sources/live_instances.h" in names and "sources/fmi_machine.h" in names


def test_long_mode_flips_ten_thousand_bits():
    assert examples(300, long=10_000) == (10_000 if LONG else 300)
