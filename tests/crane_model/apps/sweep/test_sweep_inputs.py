"""Issue 23's input defects of the sweep, its RAO tables and its flags (1, 4, 5, 7, 8, 12): each refused
at once with one ``crane-sim: error:`` line and status 2, before any case runs; a test per defect."""

from __future__ import annotations

import fcntl
import os
import threading
import time
from pathlib import Path

import pytest

from crane_model.api.discretization import parse_discretization
from crane_model.apps import cli
from crane_model.apps.sweep import annual
from crane_model.apps.sweep.run import LOCK_FILE, check_out_dir, out_dir_lock
from crane_model.apps.sweep.sweep_file import MAX_SWEEP_BYTES, load_sweep
from crane_model.errors import InputError, SpecError
from crane_model.sea.vessel import DATA, load_raos, read_raos_csv, read_raos_toml

ROOT = Path(__file__).resolve().parents[4]
DEMO = ROOT / "examples" / "sweeps" / "demo.toml"
PSV = (DATA / "psv.csv").read_text()
HEADER = "dof,omega,heading_deg,amplitude,phase_deg"


def sweep_with_raos(tmp: Path, raos_name: str) -> Path:
    """The demo sweep with the supply vessel's RAOs from ``raos_name`` (relative to the sweep file)."""
    path = tmp / "sweep.toml"
    path.write_text(DEMO.read_text().replace('raos = "psv"', f'raos = "{raos_name}"'))
    return path


def within(seconds: float, call, *args):
    """``call(*args)`` in a thread; fails the test (no hang) when it has not returned after ``seconds``."""
    out: dict = {}

    def run():
        try:
            out["value"] = call(*args)
        except BaseException as err:  # noqa: BLE001 - handed back to the test
            out["error"] = err

    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    thread.join(seconds)
    assert not thread.is_alive(), f"{call.__name__}{args} still running after {seconds} s"
    if "error" in out:
        raise out["error"]
    return out["value"]


def one_error(capsys, argv: list[str], seconds: float = 60.0) -> str:
    """Run ``crane-sim argv`` in-process: status 2 and one error line (no traceback) within ``seconds``."""
    status = within(seconds, cli.main, argv)
    err = capsys.readouterr().err
    assert status == 2, err
    assert err.count("error:") == 1 and "Traceback" not in err, err
    return err


# --------------------------------------------------------------------------- defect 1


def test_defect1_sweep_of_dev_zero_is_refused_at_once(tmp_path, capsys):
    err = one_error(capsys, ["sweep", "/dev/zero", "--out", str(tmp_path / "o")], seconds=10)
    assert "not a regular file" in err
    big = tmp_path / "big.toml"
    big.write_text("#" * (MAX_SWEEP_BYTES + 1))
    with pytest.raises(InputError, match="too large"):
        load_sweep(big)


def test_defect1_a_small_file_of_too_many_cases_is_refused_before_the_grid_is_expanded(tmp_path, capsys):
    """A 9 kB sweep file of 199 hs x 290 tp x 1000 load masses x 100000 seeds ended in a MemoryError
    traceback from grid_cells; now it is one error line within seconds, naming the count and the limit,
    and so is an n_components the model cannot take (4097 was accepted, and every case failed)."""
    import re

    from crane_model.apps.sweep.sweep_file import MAX_CASES

    text = DEMO.read_text()
    grid = {"hs": [round(0.1 * k, 1) for k in range(1, 200)], "tp": [round(1.0 + 0.1 * k, 1) for k in range(290)],
            "load_mass": [1000.0 + k for k in range(1000)]}
    for key, values in grid.items():
        text = re.sub(rf"(?m)^{key} = \[[^\]]*\]", f"{key} = {values}", text)
    text = re.sub(r"(?m)^seeds = .*$", "seeds = 100000", text)
    big = tmp_path / "many.toml"
    big.write_text(text)
    assert big.stat().st_size < 20_000
    for name in ("psv.csv", "barge.csv"):
        if (DEMO.parent / name).exists():
            (tmp_path / name).write_text((DEMO.parent / name).read_text())
    err = one_error(capsys, ["sweep", str(big), "--out", str(tmp_path / "o")], seconds=20)
    cases = 199 * 290 * 1000 * 100000
    assert f"`sweep.grid`: too many cases, got '{cases} (cells x 100000 seeds)'" in err, err
    assert f"at most {MAX_CASES} cases" in err
    components = tmp_path / "components.toml"
    components.write_text(re.sub(r"(?m)^n_components = \d+", "n_components = 4097", DEMO.read_text()))
    with pytest.raises(SpecError, match="`sweep.n_components`.*4097.*4096"):
        load_sweep(components)


def test_defect1_every_table_goes_through_the_guarded_reader(tmp_path):
    for reader in (read_raos_csv, read_raos_toml, annual.load_scatter, annual.load_metocean, annual.load_cells):
        with pytest.raises(InputError, match="not a regular file"):
            within(10, reader, "/dev/zero")
    with pytest.raises(InputError, match="not a regular file"):
        within(10, load_raos, "/dev/zero")
    os.symlink("/dev/zero", tmp_path / "zero.nc")
    with pytest.raises(InputError, match="not a regular file"):
        within(10, load_raos, tmp_path / "zero.nc")  # never handed to xarray
    os.symlink("/dev/zero", tmp_path / "zero.csv")
    with pytest.raises(SpecError, match="not a valid RAO table.*not a regular file"):
        within(10, load_sweep, sweep_with_raos(tmp_path, "zero.csv"))
    from crane_model.api.spec import load_spec

    with pytest.raises(SpecError, match="not a regular file"):
        within(10, load_spec, "/dev/zero")


# --------------------------------------------------------------------------- defect 4


def test_defect4_a_bad_rao_file_stops_the_sweep_before_any_case(tmp_path, capsys):
    (tmp_path / "bad.csv").write_text(PSV.replace(HEADER, "dof,omega,heading_deg,amplitude,amplitude,phase_deg"))
    out = tmp_path / "out"
    err = one_error(capsys, ["sweep", str(sweep_with_raos(tmp_path, "bad.csv")), "--out", str(out),
                             "--workers", "0", "--no-progress"])
    assert "supply_vessel.raos" in err and "given twice" in err
    assert not (out / "cases").exists()  # no case ran


def test_defect4_a_bad_spec_stops_the_sweep_at_load(tmp_path):
    (tmp_path / "crane.toml").write_text("[boom]\nlength = -5\n")
    path = tmp_path / "sweep.toml"
    path.write_text(DEMO.read_text().replace('[sweep]\n', '[sweep]\nspec = "crane.toml"\n', 1))
    with pytest.raises(SpecError, match="sweep.spec.*not a valid crane spec"):
        load_sweep(path)


@pytest.mark.parametrize(("flags", "expected"), [
    (["--scheduler", "garbage"], "not a scheduler address"),
    (["--scheduler", "tcp://127.0.0.1:0"], "port out of range"),
    (["--scheduler", "tcp://127.0.0.1:1"], "no Dask scheduler answers"),
    (["--scheduler", "tcp://" + "a" * 70 + ":8786"], "no Dask scheduler answers"),
    (["--workers", "-1"], "--workers"),
    (["--workers", "x"], "--workers"),
])
def test_defect4_bad_flags_are_refused_before_the_file_loads(tmp_path, capsys, flags, expected):
    start = time.monotonic()
    err = one_error(capsys, ["sweep", str(DEMO), "--out", str(tmp_path / "o"), *flags], seconds=10)
    assert expected in err and time.monotonic() - start < 6.5
    assert not (tmp_path / "o").exists()


# --------------------------------------------------------------------------- defect 5


@pytest.mark.parametrize(("edit", "expected"), [
    (lambda s: s.replace(HEADER, HEADER + ",amplitude", 1), "`amplitude` is given twice"),
    (lambda s: s.replace(HEADER, HEADER + ",extra", 1), "unknown column `extra`"),
    (lambda s: s.replace(",0.", ",\uff10.", 1), "expected a finite number"),
])
def test_defect5_bad_csv_cells_and_columns_are_refused_by_name(tmp_path, edit, expected):
    path = tmp_path / "r.csv"
    path.write_text(edit(PSV))
    with pytest.raises(InputError, match=expected):
        read_raos_csv(path)


def test_defect5_csv_numbers_are_never_coerced(tmp_path):
    lines = PSV.splitlines()
    header = next(i for i, line in enumerate(lines) if line.startswith("dof"))
    dof, omega, *rest = lines[header + 1].split(",")
    for bad in ("1_0", "\uff11", "0x10", "1.0.0", "inf"):
        lines[header + 1] = ",".join([dof, bad, *rest])
        (tmp_path / "r.csv").write_text("\n".join(lines) + "\n")
        with pytest.raises(InputError, match="column `omega`"):
            read_raos_csv(tmp_path / "r.csv")


def test_defect5_a_binary_csv_is_the_projects_error(tmp_path):
    (tmp_path / "b.csv").write_bytes(b"dof,omega\xff\xfe,heading_deg\n")
    with pytest.raises(InputError, match="not UTF-8 text"):
        read_raos_csv(tmp_path / "b.csv")
    (tmp_path / "n.csv").write_bytes(PSV.encode() + b"\x00")
    with pytest.raises(InputError, match="NUL byte"):
        read_raos_csv(tmp_path / "n.csv")


TOML_ROWS = "".join(f'[[rao]]\ndof = "{d}"\nomega = 1.0\nheading_deg = 0.0\namplitude = 0.5\nphase_deg = 0.0\n'
                    for d in ("surge", "sway", "heave", "roll", "pitch", "yaw"))


@pytest.mark.parametrize(("edit", "expected"), [
    (lambda s: s.replace("amplitude = 0.5", "amplitude = true", 1), "`amplitude` is True"),
    (lambda s: s.replace("amplitude = 0.5", 'amplitude = "0.5"', 1), "`amplitude` is '0.5'"),
    (lambda s: s.replace("omega = 1.0", "omega = 1" + "0" * 400, 1), "`omega`"),
    (lambda s: s.replace('dof = "surge"', "dof = 1", 1), "`dof` is 1"),
    (lambda s: s.replace("phase_deg = 0.0", "phase_deg = 0.0\nphase = 1.0", 1), "unknown key `phase`"),
    (lambda s: "vessel = 'x'\n" + s, "unknown key `vessel`"),
    (lambda s: "reference_point = [0, true, 0]\n" + s, "reference_point"),
    (lambda s: "name = 3\n" + s, "`name`"),
])
def test_defect5_toml_values_are_never_coerced_and_unknown_keys_refused(tmp_path, edit, expected):
    (tmp_path / "good.toml").write_text(TOML_ROWS)
    assert read_raos_toml(tmp_path / "good.toml").amplitude.max() == 0.5
    path = tmp_path / "r.toml"
    path.write_text(edit(TOML_ROWS))
    with pytest.raises(InputError, match=expected):
        read_raos_toml(path)


# --------------------------------------------------------------------------- defect 7


def test_defect7_no_tracebacks_from_sweep(tmp_path, capsys):
    out = str(tmp_path / "o")
    assert "pseudo file system" in one_error(capsys, ["sweep", str(DEMO), "--out", "/proc/x"], seconds=10)
    (tmp_path / "file").write_text("x")
    assert "not a directory" in one_error(capsys, ["sweep", str(DEMO), "--out", str(tmp_path / "file")], 10)
    assert "not a directory" in one_error(capsys, ["sweep", str(DEMO), "--out", str(tmp_path / "file" / "x")], 10)
    (tmp_path / "bin.csv").write_bytes(os.urandom(512) + b"\x00")
    assert "RAO table" in one_error(capsys, ["sweep", str(sweep_with_raos(tmp_path, "bin.csv")), "--out", out])
    (tmp_path / "deep.toml").write_text("a = " + "[" * 3000 + "]" * 3000 + "\n")
    assert "nested too deep" in one_error(capsys, ["sweep", str(tmp_path / "deep.toml"), "--out", out], 10)
    (tmp_path / "deep_raos.toml").write_text("rao = " + "[" * 3000 + "]" * 3000 + "\n")
    assert "nested too deep" in one_error(capsys, ["sweep", str(sweep_with_raos(tmp_path, "deep_raos.toml")),
                                                   "--out", out])


def test_defect7_an_unreachable_scheduler_is_a_prompt_error(tmp_path, capsys):
    start = time.monotonic()
    err = one_error(capsys, ["sweep", str(DEMO), "--out", str(tmp_path), "--scheduler", "tcp://127.0.0.1:1"], 10)
    assert "no Dask scheduler answers at 'tcp://127.0.0.1:1'" in err and time.monotonic() - start < 6


# --------------------------------------------------------------------------- defect 8


def test_defect8_sweep_of_a_fifo_and_workers_minus_one_do_not_block(tmp_path, capsys):
    fifo = tmp_path / "fifo.toml"
    os.mkfifo(fifo)
    assert "not a regular file" in one_error(capsys, ["sweep", str(fifo), "--out", str(tmp_path / "o")], 10)
    os.mkfifo(tmp_path / "fifo.csv")
    assert "not a regular file" in one_error(capsys, ["sweep", str(sweep_with_raos(tmp_path, "fifo.csv")),
                                                      "--out", str(tmp_path / "o")])
    assert "--workers" in one_error(capsys, ["sweep", str(DEMO), "--out", str(tmp_path / "o"), "--workers", "-1"],
                                    10)


# --------------------------------------------------------------------------- defect 12


def test_defect12_discretization_takes_ascii_digits_only():
    assert parse_discretization("K1W1J1").name == "K1W1J1"
    for text in ("K\uff11W1J1", "K1W\u0661J1", "K1W1J\u00b9", "K" + "9" * 5000 + "W1J1"):
        with pytest.raises(InputError, match="not of the form"):
            parse_discretization(text)


def test_defect12_a_second_sweep_on_one_out_is_refused(tmp_path, capsys):
    out = check_out_dir(tmp_path / "o")
    with out_dir_lock(out):
        # another open file description, as a second process has: flock refuses it while the first holds it
        err = one_error(capsys, ["sweep", str(DEMO), "--out", str(out), "--workers", "0", "--no-progress"])
        assert "another sweep is writing into" in err
        assert not list((out / "cases").iterdir())
    fd = os.open(out / LOCK_FILE, os.O_RDWR)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)  # released when the first sweep ends
    finally:
        os.close(fd)
