"""Sweep files: a good one loads; bad ones are refused naming the key, the value and the range; case keys."""

from __future__ import annotations

import copy
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from crane_model.apps.sweep.sweep_file import case_key, expand_cases, load_sweep, parse_sweep
from crane_model.errors import InputError, SpecError

ROOT = Path(__file__).resolve().parents[4]
DEMO = ROOT / "examples" / "sweeps" / "demo.toml"


def demo_data() -> dict:
    return tomllib.loads(DEMO.read_text())


def test_the_demo_file_loads():
    sweep = load_sweep(DEMO)
    assert sweep.seeds == tuple(range(10)) and sweep.hs == (1.0, 2.0, 3.0) and sweep.criteria.alpha == 1.0
    cases = expand_cases(sweep)
    assert len(cases) == 3 * 3 * 10  # the first round: seeds 0..9 of every cell
    assert [(c.hs, c.tp, c.seed) for c in cases[9:12]] == [(1.0, 6.0, 9), (1.0, 8.0, 0), (1.0, 8.0, 1)]


def _set(data: dict, dotted: str, value) -> None:
    *path, last = dotted.split(".")
    for part in path:
        data = data.setdefault(part, {})
    if value is _DELETE:
        del data[last]
    else:
        data[last] = value


_DELETE = object()
BAD = [  # (key set, value, the key the message names, a piece of the expected range)
    ("sweep.grid.hs", [1.0, 25.0], "sweep.grid.hs[1]", "[0, 20] m"),
    ("sweep.grid.tp", [0.5], "sweep.grid.tp[0]", "[1, 30] s"),
    ("sweep.grid.load_mass", [-5.0], "sweep.grid.load_mass[0]", "(0, 1e+06] kg"),
    ("sweep.grid.hs", [], "sweep.grid.hs", "a list of"),
    ("sweep.grid.hs", [1.0, 1.0], "sweep.grid.hs", "distinct"),
    ("sweep.duration", -1.0, "sweep.duration", "(0, 3600] s"),
    ("sweep.duration", "60 s", "sweep.duration", "not a number"),
    ("sweep.hoist_start", 40.0, "sweep.hoist_start", "below sweep.duration"),
    ("sweep.hook_speed", 0.0, "sweep.hook_speed", "(0, 5] m/s"),
    ("sweep.seeds", 0, "sweep.seeds", "[1, 100000]"),
    ("sweep.seeds", 2.5, "sweep.seeds", "not an integer"),
    ("sweep.discretization", "K3W3", "sweep.discretization", "KxWyJz"),
    ("sweep.durration", 60.0, "sweep.durration", "unknown key"),
    ("sweep.grid.hs_m", [1.0], "sweep.grid.hs_m", "unknown key"),
    ("waves", {"hs": 1}, "`waves`", "unknown key"),
    ("sea.spectrum", "bretschneider", "sea.spectrum", "jonswap or pierson_moskowitz"),
    ("sea.gamma", 0.5, "sea.gamma", "[1, 10]"),
    ("supply_vessel.raos", "no_such.csv", "supply_vessel.raos", "no such file"),
    ("supply_vessel.point", [1.0, 2.0], "supply_vessel.point", "3 numbers"),
    ("crane_vessel.location", [0.0, "x"], "crane_vessel.location", "2 numbers"),
    ("criteria.design_dynamic_coefficient", 0.9, "criteria.design_dynamic_coefficient", "(1, 5]"),
    ("criteria.max_offlead_deg", 120.0, "criteria.max_offlead_deg", "(0, 90] deg"),
    ("criteria.alpha", 0.7, "criteria.alpha", "[1, 3]"),
    ("criteria.characteristic_quantile", 0.5, "criteria.characteristic_quantile", "(0.5, 0.999]"),
    ("criteria.confidence", 1.0, "criteria.confidence", "[0.5, 0.999]"),
    ("criteria.max_event_probability", 0.0, "criteria.max_event_probability", "(0, 0.5]"),
    ("criteria.min_tension_fraction", 1.0, "criteria.min_tension_fraction", "[0, 1)"),
    ("criteria.hook_speed_rule", "iso4308", "criteria.hook_speed_rule", "en13852, dnv, api2c, none"),
    ("sweep.seeds", {"min": 0, "max": 5}, "sweep.seeds.min", "an integer in [1, 100000]"),
    ("sweep.seeds", {"min": 10, "max": 5}, "sweep.seeds.max", ">= sweep.seeds.min"),
    ("sweep.seeds", {"min": 10}, "sweep.seeds.max", "missing key"),
    ("sweep.seeds", {"min": 10, "max": 50, "batch": 0}, "sweep.seeds.batch", "[1, 100000]"),
    ("sweep.seeds", {"min": 10, "max": 50, "until": "all"}, "sweep.seeds.until", "criteria, verdict"),
    ("sweep.seeds", {"min": 10, "max": 50, "step": 2}, "sweep.seeds.step", "unknown key"),
    ("sweep.seeds", {"min": 2.5, "max": 50}, "sweep.seeds.min", "not an integer"),
    ("criteria", _DELETE, "`criteria`", "missing section"),
    ("sweep.grid", _DELETE, "`sweep.grid`", "missing section"),
    ("sweep.grid.tp", _DELETE, "sweep.grid.tp", "missing key"),
    ("sweep.duration", _DELETE, "sweep.duration", "missing key"),
]


def _id(bad: tuple) -> str:
    """The same on every xdist worker (an object's repr carries its address)."""
    return f"{bad[0]}={'(deleted)' if bad[1] is _DELETE else repr(bad[1])}"[:40]


@pytest.mark.parametrize(("key", "value", "named", "expected"), BAD, ids=[_id(b) for b in BAD])
def test_a_bad_file_is_refused_naming_the_key(key, value, named, expected):
    data = copy.deepcopy(demo_data())
    _set(data, key, value)
    with pytest.raises(SpecError) as err:
        parse_sweep(data, base=DEMO.parent)
    text = str(err.value)
    assert named in text and expected in text, text
    shown = value[-1] if isinstance(value, list) and named.endswith("]") else value
    if value is not _DELETE and not isinstance(value, dict):
        assert f"got {shown!r}" in text or f"got {float(shown)!r}" in text, text


def test_every_problem_is_reported_at_once():
    data = demo_data()
    data["sweep"]["duration"] = 0.0
    data["sea"]["spectrum"] = "x"
    data["criteria"]["colour"] = "red"
    with pytest.raises(SpecError) as err:
        parse_sweep(data, base=DEMO.parent)
    assert len(err.value.problems) == 3


def test_a_file_that_is_not_toml(tmp_path):
    (tmp_path / "bad.toml").write_text("[sweep\nduration = ")
    with pytest.raises(InputError, match="not TOML"):
        load_sweep(tmp_path / "bad.toml")
    with pytest.raises(InputError, match="cannot be read"):
        load_sweep(tmp_path / "missing.toml")


@pytest.mark.filterwarnings("ignore:.*hull overlap not checked")  # the stand-in RAO files have no hull
def test_case_keys_are_distinct_and_change_with_what_changes_the_result(tmp_path):
    cases = expand_cases(load_sweep(DEMO))
    keys = [case_key(c) for c in cases]
    assert len(set(keys)) == len(keys) and all(len(k) == 20 for k in keys)
    data = demo_data()
    data["sweep"]["discretization"] = "K3W3J3"
    assert case_key(expand_cases(parse_sweep(data, base=DEMO.parent))[0]) != keys[0]
    data = demo_data()
    data["supply_vessel"]["point"][2] += 0.5  # the deck of the lift is 0.5 m higher (geometry.deck_height)
    assert case_key(expand_cases(parse_sweep(data, base=DEMO.parent))[0]) != keys[0]
    data = demo_data()
    data["supply_vessel"]["freeboard"] = 1.5  # hull dimensions feed the overlap check only: the same key
    assert case_key(expand_cases(parse_sweep(data, base=DEMO.parent))[0]) == keys[0]
    data = demo_data()
    data["criteria"]["max_offlead_deg"] = 2.0  # criteria do not change a case's result
    assert case_key(expand_cases(parse_sweep(data, base=DEMO.parent))[0]) == keys[0]
    # an RAO file counts by its contents, not its path (valid tables: a bad one is refused at load time)
    from crane_model.sea.vessel import DATA

    table = (DATA / "psv.csv").read_text()
    for name, text in (("a.csv", table), ("b.csv", table), ("c.csv", table + "# another file\n")):
        (tmp_path / name).write_text(text)
    found = {}
    for name in ("a.csv", "b.csv", "c.csv"):
        data = demo_data()
        data["supply_vessel"]["raos"] = name
        found[name] = case_key(expand_cases(parse_sweep(data, base=tmp_path))[0])
    assert found["a.csv"] == found["b.csv"] != found["c.csv"]


def test_case_keys_are_stable_across_processes():
    code = ("from crane_model.apps.sweep.sweep_file import case_key, expand_cases, load_sweep\n"
            f"print(case_key(expand_cases(load_sweep({str(DEMO)!r}))[7]))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=120,
                          env={"PYTHONPATH": str(ROOT), "PYTHONHASHSEED": "123", "PATH": "/usr/bin:/bin"})
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == case_key(expand_cases(load_sweep(DEMO))[7])


def test_the_criteria_defaults_and_the_seed_policies():
    sweep = load_sweep(DEMO)
    c = sweep.criteria
    assert (c.characteristic_quantile, c.confidence, c.max_event_probability, c.min_tension_fraction,
            c.hook_speed_rule) == (0.9, 0.9, 0.1, 0.1, "en13852")
    a = sweep.adaptive  # the demo adds seeds until decided
    assert (a.min, a.max, a.batch, a.until) == (10, 200, 10, "criteria")
    data = demo_data()
    data["sweep"]["seeds"] = 4
    assert parse_sweep(data, base=DEMO.parent).adaptive is None  # a count: the fixed seeds, as before
    data["criteria"].update(characteristic_quantile=0.95, confidence=0.8, max_event_probability=0.05,
                            min_tension_fraction=0.0, hook_speed_rule="none")
    data["sweep"]["seeds"] = {"min": 10, "max": 200}
    sweep = parse_sweep(data, base=DEMO.parent)
    c = sweep.criteria
    assert (c.characteristic_quantile, c.confidence, c.max_event_probability, c.min_tension_fraction,
            c.hook_speed_rule) == (0.95, 0.8, 0.05, 0.0, "none")
    a = sweep.adaptive
    assert (a.min, a.max, a.batch, a.until) == (10, 200, 10, "criteria")  # batch defaults to min
    assert sweep.seeds == tuple(range(10))  # the first round
    assert len(expand_cases(sweep)) == 9 * 10
    assert [c.seed for c in expand_cases(sweep, seeds=[10, 11])[:3]] == [10, 11, 10]
    data["sweep"]["seeds"] = {"min": 4, "max": 8, "batch": 2, "until": "verdict"}
    a = parse_sweep(data, base=DEMO.parent).adaptive
    assert (a.min, a.max, a.batch, a.until) == (4, 8, 2, "verdict")
    data["sweep"]["seeds"] = [3, 5, 9]
    assert parse_sweep(data, base=DEMO.parent).seeds == (3, 5, 9)


def test_the_dnv_hook_speed_rule_says_it_leaves_h_undecided(tmp_path):
    # DNV-ST-0378 gives the rows no minimum hoisting speed (crane_model.sea.standards), so the rule is
    # accepted but says, at load time, that H cannot pass with it
    text = DEMO.read_text().replace("\n[criteria]\n", '\n[criteria]\nhook_speed_rule = "dnv"\n')
    path = tmp_path / "dnv.toml"
    path.write_text(text)
    with pytest.warns(UserWarning, match="H is undecided"):
        sweep = load_sweep(path)
    assert sweep.criteria.hook_speed_rule == "dnv"
    assert any("DNV-ST-0378" in note for note in sweep.notes)
