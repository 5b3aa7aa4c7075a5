"""Fuzz issue 23's file surfaces in-process: mutated sweep files (byte flips, truncations, type swaps, deep
nesting, huge numbers, unknown keys), mutated RAO CSV and TOML tables, and ``crane-sim sweep`` /
``operability`` flags. Every input gives a result or one InputError/SpecError (the CLI: status 2 with
one error line), never another exception, never a hang (each input bounded in time).

``make test`` runs a few dozen per surface; ``CRANE_FUZZ=long`` runs 10,000 per surface (fuzz_budget)."""

from __future__ import annotations

import time
import tomllib
from pathlib import Path

import pytest
from fuzz_budget import examples, report
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from crane_model.apps import cli
from crane_model.apps.sweep.sweep_file import load_sweep
from crane_model.errors import InputError, SpecError
from crane_model.sea.vessel import DATA, read_raos_csv, read_raos_toml

ROOT = Path(__file__).resolve().parents[3]
DEMO_TEXT = (ROOT / "examples" / "sweeps" / "demo.toml").read_text()


def _two_frequencies(table: str) -> str:
    """The table's rows at its two lowest frequencies, every dof and heading: a full grid (the reader
    takes it, so mutations reach past the grid check) that is small enough to fuzz fast."""
    comments = [line for line in table.splitlines() if line.startswith("#")]
    header, *rows = [line for line in table.splitlines() if line and not line.startswith("#")]
    at = header.split(",").index("omega")
    lowest = sorted({float(row.split(",")[at]) for row in rows})[:2]
    return "\n".join([*comments, header, *(row for row in rows if float(row.split(",")[at]) in lowest)]) + "\n"


PSV_CSV = _two_frequencies((DATA / "psv.csv").read_text())  # 144 rows
RAO_TOML = "".join(f'[[rao]]\ndof = "{d}"\nomega = 1.0\nheading_deg = 0.0\namplitude = 0.5\nphase_deg = 0.0\n'
                   for d in ("surge", "sway", "heave", "roll", "pitch", "yaw"))
PER_INPUT_S = 5.0  # one input's bound: a loader answers in milliseconds; a hang shows as a failure


def fuzz(n: int) -> settings:
    """n inputs in ``make test``, 10,000 with CRANE_FUZZ=long; no deadline (each input is bounded below)."""
    return settings(max_examples=examples(n, long=10_000), deadline=None, database=None,
                    suppress_health_check=list(HealthCheck))

SWAPS = ["true", '"0.5"', "[]", "{}", "1e999", "-1e308", "99999999999999999999", "nan", "inf", '"\\u0000"',
         "[[[[1]]]]", "{ a = 1 }", '"K\uff11W1J1"', "0", "-0.0", '""']

CELLS = ["", "x", "1_0", "\uff11", "nan", "1e999", "\x00", "true", "-1"]


@st.composite
def mutated(draw, text: str) -> bytes:
    """``text`` with a mutation: byte flips, a truncation, a value swapped for another type, deep nesting,
    a huge number or an unknown key."""
    data = bytearray(text.encode())
    kind = draw(st.sampled_from(["flip", "truncate", "swap", "nest", "unknown", "insert"]))
    if kind == "flip":
        for _ in range(draw(st.integers(1, 8))):
            i = draw(st.integers(0, len(data) - 1))
            data[i] ^= 1 << draw(st.integers(0, 7))
    elif kind == "truncate":
        data = data[:draw(st.integers(0, len(data)))]
    elif kind == "swap":
        lines = text.splitlines()
        candidates = [n for n, line in enumerate(lines) if "=" in line or "," in line]
        n = draw(st.sampled_from(candidates))
        sep = "=" if "=" in lines[n] else ","
        head, _, _ = lines[n].rpartition(sep) if sep == "," else lines[n].partition(sep)
        value = draw(st.sampled_from(SWAPS if sep == "=" else CELLS))
        lines[n] = f"{head}{sep}{value}"
        data = bytearray(("\n".join(lines) + "\n").encode(errors="surrogatepass"))
    elif kind == "nest":
        depth = draw(st.sampled_from([10, 100, 1000, 3000]))
        data += f"\ndeep = {'[' * depth}{']' * depth}\n".encode()
    elif kind == "unknown":
        data = bytearray(f"{draw(st.sampled_from(['zz', 'name', 'rao', 'sweep']))} = 1\n".encode()) + data
    else:
        i = draw(st.integers(0, len(data)))
        data[i:i] = draw(st.binary(min_size=1, max_size=16))
    return bytes(data)


def bounded(call, *args, counts: dict | None = None) -> None:
    """``call(*args)``: a result or InputError/SpecError, within PER_INPUT_S; ``counts`` tallies the
    inputs, the accepted and the refused (for fuzz_budget.report)."""
    start = time.monotonic()
    outcome = "accepted"
    try:
        call(*args)
    except (InputError, SpecError):
        outcome = "refused"
    assert time.monotonic() - start < PER_INPUT_S, f"{call.__name__} took {time.monotonic() - start:.1f} s"
    if counts is not None:
        counts["inputs"] += 1
        counts[outcome] += 1


def tally() -> dict:
    return {"inputs": 0, "accepted": 0, "refused": 0}


def test_the_fuzzed_bases_are_accepted_as_they_are(tmp_path):
    """The mutations start from files the readers take (the first RAO CSV base, a part of a table, was
    refused as an incomplete grid, so 10,000 mutations of it tested only that refusal)."""
    (tmp_path / "r.csv").write_text(PSV_CSV)
    (tmp_path / "r.toml").write_text(RAO_TOML)
    assert read_raos_csv(tmp_path / "r.csv") is not None and read_raos_toml(tmp_path / "r.toml") is not None


def test_fuzz_rao_csv(tmp_path_factory):
    path = tmp_path_factory.mktemp("csv") / "r.csv"

    @fuzz(40)
    @given(mutated(PSV_CSV))
    def check(data):
        path.write_bytes(data)
        bounded(read_raos_csv, path, counts=counts)

    counts = tally()
    check()
    report("RAO CSV files", **counts)


def test_fuzz_rao_toml(tmp_path_factory):
    path = tmp_path_factory.mktemp("toml") / "r.toml"

    @fuzz(40)
    @given(mutated(RAO_TOML))
    def check(data):
        path.write_bytes(data)
        bounded(read_raos_toml, path, counts=counts)

    counts = tally()
    check()
    report("RAO TOML files", **counts)


def test_fuzz_sweep_files(tmp_path_factory):
    folder = tmp_path_factory.mktemp("sweep")
    (folder / "r.csv").write_text((DATA / "psv.csv").read_text())
    path = folder / "s.toml"

    @fuzz(40)
    @given(mutated(DEMO_TEXT))
    def check(data):
        path.write_bytes(data)
        try:
            tomllib.loads(data.decode())
        except (UnicodeDecodeError, tomllib.TOMLDecodeError, RecursionError):
            pass
        bounded(load_sweep, path, counts=counts)

    counts = tally()
    check()
    report("sweep files", **counts)


FLAG_VALUES = st.sampled_from(["-1", "0", "x", "", "1e3", "tcp://", "tcp://127.0.0.1:1", "tcp://[::1]:99999",
                               "garbage", "/proc/x", "/dev/zero", "/no/such", "nan", "inf", "\x00", "K\uff11"])


@pytest.mark.parametrize("command", ["sweep", "operability"])
def test_fuzz_sweep_and_operability_flags(tmp_path_factory, capsys, command):
    folder = tmp_path_factory.mktemp("flags")
    (folder / "file").write_text("x")
    paths = st.sampled_from([str(folder / "file"), str(folder), "/proc/x", "/dev/zero", "/no/such", "\x00"])
    options = {"sweep": ["--out", "--scheduler", "--workers"],
               "operability": ["--scatter", "--metocean", "--duration", "--contingency", "--alpha", "--heading",
                               "--load-mass", "--hook-speed", "--max-gap", "--control"]}[command]

    @fuzz(30)
    @given(st.one_of(paths, FLAG_VALUES),
           st.lists(st.tuples(st.sampled_from(options), st.one_of(paths, FLAG_VALUES)), max_size=4))
    def check(first, flags):
        argv = [command, first] + [part for pair in flags for part in pair]
        if command == "sweep" and "--out" not in argv:
            argv += ["--out", "/proc/x"]  # never a real sweep: each input must be refused, quickly
        start = time.monotonic()
        status = cli.main(argv)
        err = capsys.readouterr().err
        assert time.monotonic() - start < PER_INPUT_S + 6  # a scheduler probe waits up to 5 s
        assert status == 2 and "Traceback" not in err and err.count("error:") == 1, (argv, err)
        counts["inputs"] += 1
        counts["refused"] += 1

    counts = tally()
    check()
    report(f"{command} flags", **counts)
