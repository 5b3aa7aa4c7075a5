"""Tests of crane_model.api.spec: loading, merging, validation messages, TOML round trip."""

from __future__ import annotations

import ast
import dataclasses
import math
import tomllib
from importlib.resources import files

import pytest

from crane_model.api import spec as spec_module
from crane_model.api.spec import (
    HARMONIC_RULES,
    LENGTH,
    RULES,
    SECTION_TYPES,
    CraneSpec,
    DeckMotionSpec,
    Harmonic,
    HoistRopeSpec,
    Rule,
    checked,
    dumps_spec,
    load_spec,
    rules_of,
    spec_from_dict,
    spec_to_dict,
)
from crane_model.errors import SpecError

REFERENCE = files("crane_model") / "data" / "reference_crane.toml"


def problems_of(data: dict) -> list[str]:
    """The problems spec_from_dict reports for ``data`` (it must raise)."""
    with pytest.raises(SpecError) as info:
        spec_from_dict(data)
    return info.value.problems


def only_problem(data: dict) -> str:
    problems = problems_of(data)
    assert len(problems) == 1, problems
    return problems[0]


# ---------------------------------------------------------------- defaults


def test_default_spec_has_reference_values():
    spec = load_spec()
    assert isinstance(spec, CraneSpec)
    assert spec.environment.gravity == 9.81
    assert spec.pedestal.height == 31.9
    assert spec.pedestal.flange_radius == 1.945
    assert spec.boom.length == 59.0
    assert spec.hoist_rope.reeving == 2
    assert type(spec.hoist_rope.reeving) is int
    assert spec.luffing_rope.stiffness == 5.0e7
    assert spec.deck.height == -25.0
    assert spec.king_frame.center_of_mass == (-2.0, 0.0, 3.0)
    assert all(type(x) is float for x in spec.king_frame.center_of_mass)
    assert spec.king_frame.inertia == (1.2e6, 1.5e6, 1.0e6)
    harmonics = spec.base_motion.harmonics
    assert len(harmonics) == 3
    assert harmonics[0] == Harmonic(dof="z", amplitude=1.2, omega=0.52, phase=1.57)
    assert [h.omega for h in harmonics] == [0.52, 1.04, 1.56]
    assert spec.deck_motion.harmonics == ()
    table = spec.equivalent_pedestal.fem_table
    assert isinstance(table, tuple) and len(table) == 20
    assert table[0] == (2.0e6, 4.25e-3, 0.52e-3)
    assert table[-1] == (40.0e6, 84.98e-3, 15.74e-3)


def test_spec_is_frozen_and_hashable():
    spec = load_spec()
    with pytest.raises(dataclasses.FrozenInstanceError):
        spec.pedestal.height = 1.0  # type: ignore[misc]
    assert hash(spec) == hash(load_spec())
    assert load_spec() == spec


def test_schema_mirrors_reference_toml():
    reference = tomllib.loads(REFERENCE.read_text(encoding="utf-8"))
    assert [f.name for f in dataclasses.fields(CraneSpec)] == list(reference)
    assert list(RULES) == list(reference) == list(SECTION_TYPES)
    for name, section in reference.items():
        cls = SECTION_TYPES[name]
        assert [f.name for f in dataclasses.fields(cls)] == list(section), name
        assert list(RULES[name]) == list(section), name


def test_every_key_is_declared_once_with_its_rule():
    """RULES is derived from the dataclass fields: each field of a section (and of a harmonic) carries
    exactly one Rule, and RULES holds that very Rule object for that field and nothing else."""
    tables = [(cls, RULES[name]) for name, cls in SECTION_TYPES.items()] + [(Harmonic, HARMONIC_RULES)]
    for cls, rules in tables:
        fields = dataclasses.fields(cls)
        assert list(rules) == [f.name for f in fields], cls.__name__
        for f in fields:
            rule = f.metadata[spec_module._RULE]
            assert isinstance(rule, Rule), f"{cls.__name__}.{f.name}"
            assert rules[f.name] is rule, f"{cls.__name__}.{f.name}"
            assert rule.kind in spec_module._PARSERS, f"{cls.__name__}.{f.name}"
    assert SECTION_TYPES == {f.name: type(getattr(load_spec(), f.name)) for f in dataclasses.fields(CraneSpec)}


def test_a_key_without_a_rule_is_refused():
    @dataclasses.dataclass(frozen=True)
    class Section:
        good: float = checked(LENGTH)
        bare: float

    with pytest.raises(TypeError, match=r"^Section\.bare: a spec key without a Rule"):
        rules_of(Section)
    with pytest.raises(TypeError, match=r"^checked\(\) takes a Rule"):
        checked(10.0)  # type: ignore[arg-type]


def test_no_second_table_of_keys_in_spec_module():
    """No dict literal in spec.py is keyed by a section or key name: the keys are declared only as fields."""
    names = set(RULES) | set(HARMONIC_RULES) | {k for rules in RULES.values() for k in rules}
    tree = ast.parse(open(spec_module.__file__, encoding="utf-8").read())
    for node in ast.walk(tree):
        if isinstance(node, ast.Dict):
            keys = {k.value for k in node.keys if isinstance(k, ast.Constant) and isinstance(k.value, str)}
            if keys == set(spec_module._PARSERS):  # the parsers by Rule.kind ("harmonics", "fem_table", ...)
                continue
            assert not keys & names, f"line {node.lineno}: a second declaration of {sorted(keys & names)}"
        if isinstance(node, ast.Call) and getattr(node.func, "id", None) == "dict":
            keywords = {k.arg for k in node.keywords}
            assert not keywords & names, f"line {node.lineno}: a second declaration of {sorted(keywords & names)}"


# ---------------------------------------------------------------- merging


def test_partial_user_file_merges_over_defaults(tmp_path):
    path = tmp_path / "crane.toml"
    path.write_text("[boom]\nlength = 60\n\n[hoist_rope]\nreeving = 4\n", encoding="utf-8")
    spec = load_spec(path)
    default = load_spec()
    assert spec.boom.length == 60.0 and type(spec.boom.length) is float
    assert spec.hoist_rope.reeving == 4
    assert spec.boom == dataclasses.replace(default.boom, length=60.0)
    assert spec.hoist_rope == dataclasses.replace(default.hoist_rope, reeving=4)
    assert spec.pedestal == default.pedestal
    assert spec.base_motion == default.base_motion
    assert load_spec(str(path)) == spec


def test_user_list_replaces_the_default_list(tmp_path):
    path = tmp_path / "crane.toml"
    path.write_text(
        "[[base_motion.harmonics]]\n"
        'dof = "z"\namplitude = 1.5\nomega = 0.7853981633974483\nphase = 0.0\n'
        "\n[deck_motion]\n"
        'harmonics = [{ dof = "roll", amplitude = 0.05, omega = 0.6, phase = 0.0 }]\n',
        encoding="utf-8",
    )
    spec = load_spec(path)
    assert spec.base_motion.harmonics == (Harmonic("z", 1.5, 0.7853981633974483, 0.0),)
    assert spec.deck_motion == DeckMotionSpec((Harmonic("roll", 0.05, 0.6, 0.0),))


def test_overrides_apply_after_the_file(tmp_path):
    path = tmp_path / "crane.toml"
    path.write_text("[luffing_rope]\nstiffness = 2e7\ndamping_time = 0.02\n", encoding="utf-8")
    assert load_spec(overrides={"luffing_rope": {"stiffness": 1e11}}).luffing_rope.stiffness == 1e11
    spec = load_spec(path, overrides={"luffing_rope": {"stiffness": 1e11}})
    assert spec.luffing_rope.stiffness == 1e11
    assert spec.luffing_rope.damping_time == 0.02
    # Python-side values are accepted too: tuples and Harmonic instances.
    spec = load_spec(overrides={
        "king_frame": {"center_of_mass": (-1.0, 0.0, 2.0)},
        "base_motion": {"harmonics": [Harmonic("pitch", 0.1, 0.5, 0.0)]},
    })
    assert spec.king_frame.center_of_mass == (-1.0, 0.0, 2.0)
    assert spec.base_motion.harmonics == (Harmonic("pitch", 0.1, 0.5, 0.0),)


def test_overrides_are_validated(tmp_path):
    path = tmp_path / "crane.toml"
    path.write_text("[boom]\nlength = 60.0\n", encoding="utf-8")
    with pytest.raises(SpecError) as info:
        load_spec(path, overrides={"luffing_rope": {"stifness": 1e11}, "boom": {"length": -1.0}})
    assert info.value.problems == [
        "`boom.length`: out of range, got -1.0; expected a finite number > 0 and <= 1000 m",
        ("`luffing_rope.stifness`: unknown key, got 'stifness'; "
         "expected one of: stiffness, damping_time, falls, stiffness_law, youngs_modulus, area"),
    ]


# ---------------------------------------------------------------- messages


def test_unknown_key():
    assert only_problem({"boom": {"lenght": 60.0}}) == (
        "`boom.lenght`: unknown key, got 'lenght'; expected one of: length, "
        "bending_stiffness_luffing, bending_stiffness_slewing, torsional_stiffness, "
        "mass_per_length, radius_of_gyration_transverse, radius_of_gyration_polar"
    )


def test_unknown_section():
    message = only_problem({"bom": {"length": 60.0}})
    assert message.startswith(
        "`bom`: unknown section, got 'bom'; expected one of: environment, pedestal, king_frame, "
    )
    assert message.endswith("deck_motion, equivalent_pedestal")


def test_section_that_is_not_a_table():
    assert only_problem({"deck": 5}) == (
        "`deck`: wrong type, int is not a table, got 5; "
        "expected a table with keys: height, stiffness, damping, friction, friction_coefficient, "
        "friction_stiffness"
    )


def test_wrong_types():
    assert only_problem({"boom": {"length": "59"}}) == (
        "`boom.length`: wrong type, str is not a number, got '59'; expected a finite number > 0 and <= 1000 m"
    )
    assert only_problem({"environment": {"gravity": True}}) == (
        "`environment.gravity`: wrong type, bool is not a number, got True; "
        "expected a finite number > 0 and <= 100 m/s^2"
    )
    assert only_problem({"king_frame": {"boom_heel": [2.5, 0.0]}}) == (
        "`king_frame.boom_heel`: wrong length, 2 elements instead of 3, got [2.5, 0.0]; "
        "expected a list of 3 finite numbers from -1000 to 1000 (m)"
    )
    assert only_problem({"king_frame": {"boom_heel": 2.5}}) == (
        "`king_frame.boom_heel`: wrong type, float is not a list, got 2.5; "
        "expected a list of 3 finite numbers from -1000 to 1000 (m)"
    )
    assert only_problem({"king_frame": {"hoist_drum": [-3.0, "0", 1.5]}}) == (
        "`king_frame.hoist_drum[1]`: wrong type, str is not a number, got '0'; "
        "expected a finite number from -1000 to 1000 m"
    )
    assert only_problem({"hoist_rope": {"reeving": 2.0}}) == (
        "`hoist_rope.reeving`: wrong type, float is not an integer, got 2.0; "
        "expected an integer in 1..12"
    )


def test_nan_and_inf(tmp_path):
    assert only_problem({"pedestal": {"height": math.nan}}) == (
        "`pedestal.height`: not finite, got nan; expected a finite number > 0 and <= 1000 m"
    )
    assert only_problem({"deck": {"height": -math.inf}}) == (
        "`deck.height`: not finite, got -inf; expected a finite number from -1000 to 1000 m"
    )
    path = tmp_path / "crane.toml"
    path.write_text("[king_frame]\ninertia = [1.2e6, nan, 1.0e6]\n", encoding="utf-8")
    with pytest.raises(SpecError) as info:
        load_spec(path)
    assert info.value.problems == [
        "`king_frame.inertia[1]`: not finite, got nan; expected a finite number > 0 and <= 1e+13 kg m^2"
    ]


def test_physical_ranges():
    assert only_problem({"king_frame": {"mass": -80000.0}}) == (
        "`king_frame.mass`: out of range, got -80000.0; expected a finite number > 0 and <= 1e+08 kg"
    )
    assert only_problem({"sde": {"damping_time": 1.0}}) == (
        "`sde.damping_time`: out of range, got 1.0; expected a finite number >= 0 and < 1 (s)"
    )
    assert only_problem({"hoist": {"no_load_speed_ratio": 1.0}}) == (
        "`hoist.no_load_speed_ratio`: out of range, got 1.0; expected a finite number > 1 and <= 100"
    )
    assert only_problem({"deck": {"damping": -1.0}}) == (
        "`deck.damping`: out of range, got -1.0; expected a finite number from 0 to 1e+12 N s/m"
    )
    assert only_problem({"pedestal": {"wall_thickness": 1.8}}) == (
        "`pedestal.wall_thickness`: out of range, got 1.8; "
        "expected a finite number > 0 and < outer_diameter/2 = 1.77"
    )
    # Edge values that are allowed.
    spec = spec_from_dict({"sde": {"damping_time": 0.0}, "deck": {"damping": 0, "height": 3.0},
                           "hoist": {"max_torque_ratio": 1}})
    assert spec.sde.damping_time == 0.0 and spec.hoist.max_torque_ratio == 1.0


@pytest.mark.parametrize("reeving", [0, 13, -2])
def test_reeving_out_of_range(reeving):
    assert only_problem({"hoist_rope": {"reeving": reeving}}) == (
        f"`hoist_rope.reeving`: out of range, got {reeving}; expected an integer in 1..12"
    )


def test_reeving_limits_are_allowed():
    assert spec_from_dict({"hoist_rope": {"reeving": 1}}).hoist_rope.reeving == 1
    assert spec_from_dict({"hoist_rope": {"reeving": 12}}).hoist_rope == HoistRopeSpec(
        youngs_modulus=1.0e11, area=6.1e-4, reeving=12, damping_time=0.01)


def test_bad_harmonics():
    base = {"dof": "z", "amplitude": 1.0, "omega": 0.5, "phase": 0.0}
    harmonics = [base, base, {**base, "dof": "heave"}]
    assert only_problem({"base_motion": {"harmonics": harmonics}}) == (
        "`base_motion.harmonics[2].dof`: unknown degree of freedom, got 'heave'; "
        "expected one of: x, y, z, roll, pitch, yaw"
    )
    amplitude = only_problem({"deck_motion": {"harmonics": [{**base, "dof": "roll"}]}})
    assert amplitude.startswith(
        "`deck_motion.harmonics[0].amplitude`: out of range, got 1.0; "
        "expected a finite number with |amplitude| <= 50 m for x, y, z and <= 0.5 rad"
    )
    assert only_problem({"base_motion": {"harmonics": [{**base, "omega": -0.1}]}}) == (
        "`base_motion.harmonics[0].omega`: out of range, got -0.1; "
        "expected a finite number >= 0 and <= 100 (rad/s)"
    )
    problems = problems_of({"base_motion": {"harmonics": [
        {"dof": "z", "amplitude": 1.0, "omega": 0.5, "freq": 1.0}, 7]}})
    assert problems == [
        ("`base_motion.harmonics[0].freq`: unknown key, got 'freq'; "
         "expected one of: dof, amplitude, omega, phase"),
        "`base_motion.harmonics[0].phase`: missing key, got nothing; expected a finite number from -1000 to 1000 rad",
        ("`base_motion.harmonics[1]`: wrong type, int is not a table, got 7; "
         "expected a table with keys: dof, amplitude, omega, phase"),
    ]


def fem_rows() -> list[list[float]]:
    return spec_to_dict(load_spec())["equivalent_pedestal"]["fem_table"]


def test_fem_table_ordering():
    rows = fem_rows()
    rows[3], rows[4] = rows[4], rows[3]  # M_k: ..., 6e6, 10e6, 8e6, 12e6, ...
    assert only_problem({"equivalent_pedestal": {"fem_table": rows}}) == (
        "`equivalent_pedestal.fem_table[4]`: M_k not strictly increasing, "
        "got [8000000.0, 0.017, 0.00293]; expected M_k > 10000000.0 (the M_k of row 3)"
    )


FEM_ROW = "3 finite numbers > 0: [M_k (N m) <= 1e+12, dU_y (m) <= 10, dU_z (m) <= 10]"


def test_fem_table_rows():
    rows = fem_rows()
    rows[3] = [8.0e6, -17.0e-3, 2.93e-3]
    rows[5] = [12.0e6, 25.5e-3]
    assert problems_of({"equivalent_pedestal": {"fem_table": rows}}) == [
        ("`equivalent_pedestal.fem_table[3]`: out of range, got [8000000.0, -0.017, 0.00293]; "
         f"expected {FEM_ROW}"),
        ("`equivalent_pedestal.fem_table[5]`: wrong length, 2 numbers instead of 3, "
         f"got [12000000.0, 0.0255]; expected {FEM_ROW}"),
    ]
    message = only_problem({"equivalent_pedestal": {"fem_table": [[2.0e6, 4.25e-3, 0.52e-3]]}})
    assert message.startswith(
        "`equivalent_pedestal.fem_table`: too few rows (1), got [[2000000.0, 0.00425, 0.00052]]; "
        "expected a list of at least 2 rows"
    )
    rows = fem_rows()
    rows[-1][2] = 2.0
    assert only_problem({"equivalent_pedestal": {"fem_table": rows}}) == (
        "`equivalent_pedestal.fem_table[19]`: dU_z not below the flange radius, "
        "got [40000000.0, 0.08498, 2.0]; expected dU_z < pedestal.flange_radius = 1.945"
    )


def test_inertia_triangle_inequality():
    assert only_problem({"king_frame": {"inertia": [1.0e6, 1.0e6, 3.0e6]}}) == (
        "`king_frame.inertia`: principal moments violate the triangle inequality, "
        "got [1000000.0, 1000000.0, 3000000.0]; "
        "expected 3 finite numbers > 0 and <= 1e+13 (kg m^2), each <= the sum of the other two"
    )
    assert only_problem({"king_frame": {"inertia": [1.0e6, 0.0, 1.0e6]}}) == (
        "`king_frame.inertia[1]`: out of range, got 0.0; expected a finite number > 0 and <= 1e+13 kg m^2"
    )
    # A flat body (equality) is allowed.
    assert spec_from_dict({"king_frame": {"inertia": [1.0, 2.0, 3.0]}}).king_frame.inertia == (
        1.0, 2.0, 3.0)


def test_all_problems_of_a_file_are_reported_together(tmp_path):
    path = tmp_path / "crane.toml"
    path.write_text(
        "[bom]\nlength = 60.0\n"
        "[boom]\nlenght = 60.0\n"
        "[pedestal]\nheight = nan\n"
        "[king_frame]\nmass = -1.0\n"
        "[hoist_rope]\nreeving = 20\n"
        "[base_motion]\n"
        'harmonics = [{ dof = "surge", amplitude = 1.0, omega = 1.0, phase = 0.0 }]\n',
        encoding="utf-8",
    )
    with pytest.raises(SpecError) as info:
        load_spec(path)
    problems = info.value.problems
    assert len(problems) == 6
    keys = sorted(p.split("`")[1] for p in problems)
    assert keys == ["base_motion.harmonics[0].dof", "bom", "boom.lenght", "hoist_rope.reeving",
                    "king_frame.mass", "pedestal.height"]
    assert str(info.value).startswith("6 problems in the crane spec:\n  `")
    assert isinstance(info.value, ValueError)


def test_unreadable_file(tmp_path):
    missing = tmp_path / "no-such-crane.toml"
    with pytest.raises(SpecError) as info:
        load_spec(missing)
    assert info.value.problems == [
        (f"`{missing}`: cannot read the spec file, got 'No such file or directory'; "
         "expected a readable TOML file"),
    ]
    with pytest.raises(SpecError) as info:
        load_spec(tmp_path)  # a directory
    assert len(info.value.problems) == 1
    assert info.value.problems[0].startswith(f"`{tmp_path}`: not a regular file, got ")


def test_bad_toml_syntax(tmp_path):
    path = tmp_path / "broken.toml"
    path.write_text("[boom\nlength = 60.0\n", encoding="utf-8")
    with pytest.raises(SpecError) as info:
        load_spec(path)
    [message] = info.value.problems
    assert message.startswith(f"`{path}`: TOML syntax error, got ")
    assert "line 1" in message
    assert message.endswith("; expected a valid TOML document")


def test_top_level_must_be_a_table():
    assert only_problem([1, 2]) == (  # type: ignore[arg-type]
        "`<spec>`: wrong type, list is not a table, got [1, 2]; expected a table of sections: "
        "environment, pedestal, king_frame, frame, boom, sde, hoist_rope, luffing_rope, hoist, "
        "slew, luffing_winch, deck, base_motion, deck_motion, equivalent_pedestal"
    )


# ---------------------------------------------------------------- round trip


def test_round_trip_through_toml_and_dict(tmp_path):
    default = load_spec()
    spec = dataclasses.replace(
        default,
        boom=dataclasses.replace(default.boom, length=61.25),
        deck_motion=DeckMotionSpec((Harmonic("roll", -0.05, 0.6, 1e-3),
                                    Harmonic("x", 12.5, 1.0 / 3.0, -2.0))),
    )
    for s in (default, spec):
        text = dumps_spec(s)
        assert spec_from_dict(tomllib.loads(text)) == s
        assert spec_from_dict(spec_to_dict(s)) == s
        path = tmp_path / "dumped.toml"
        path.write_text(text, encoding="utf-8")
        assert load_spec(path) == s
    data = spec_to_dict(spec)
    assert data["king_frame"]["inertia"] == [1.2e6, 1.5e6, 1.0e6]
    assert data["deck_motion"]["harmonics"][1] == {
        "dof": "x", "amplitude": 12.5, "omega": 1.0 / 3.0, "phase": -2.0}


def test_dumps_spec_is_readable_toml():
    text = dumps_spec(load_spec())
    assert "[pedestal]\nheight = 31.9\n" in text
    assert "youngs_modulus = 2.1e+11\n" in text
    assert "reeving = 2\n" in text
    assert "harmonics = []\n" in text
    assert '  { dof = "z", amplitude = 1.2, omega = 0.52, phase = 1.57 },\n' in text
