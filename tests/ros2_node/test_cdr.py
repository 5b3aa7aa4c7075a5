"""ros2_node.cdr: the generated CDR encoders give mcap_ros2's bytes for every message type the project
writes (Hypothesis-made messages, then the builders' messages of a short run), the bytes decode with
mcap_ros2's decoder to the values given, and an input the generated code does not take is encoded (or
refused) by mcap_ros2's encoder."""

from __future__ import annotations

import copy
import math
import struct
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import pytest
from fuzz_budget import examples
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from mcap.reader import make_reader
from mcap_ros2._dynamic import generate_dynamic

from crane_model.api.build import build_simulator
from crane_model.api.run_record import make_record
from crane_model.api.scenarios import SCENARIOS
from crane_model.api.slices import run_in_slices
from crane_model.signals import INPUT_NAMES
from ros2_node import cdr, mcap_log
from ros2_node.mcap_log import FLOAT64, McapLog, RunLog, message_definition, topic
from ros2_node.replay import KNOWN_TYPES
from ros2_node.topics import TOPICS

# every type the project writes (the run log, the node's built messages) or reads (the node's inputs)
COVERED = frozenset({
    FLOAT64, "std_msgs/msg/Bool", "rosgraph_msgs/msg/Clock", "geometry_msgs/msg/PointStamped",
    "geometry_msgs/msg/WrenchStamped", "sensor_msgs/msg/JointState", "tf2_msgs/msg/TFMessage",
    "visualization_msgs/msg/MarkerArray", "diagnostic_msgs/msg/DiagnosticArray", "nav_msgs/msg/Odometry",
    "geometry_msgs/msg/AccelStamped", "std_msgs/msg/Float64MultiArray",
})

# every primitive type, scalar and in every kind of array, defaults, bounds, nested and empty messages
ALL_TYPES = "test_msgs/msg/AllTypes"
ALL_TYPES_TEXT = """\
bool b
byte y
char c
float32 f
float64 d
int8 i8
uint8 u8
int16 i16
uint16 u16
int32 i32
uint32 u32
int64 i64
uint64 u64
string s
string<=3 bounded_s
float64 with_default 1.5
float32 f_default -2.5
bool flag_default true
int32 int_default -7
uint8 byte_default 200
string str_default "h\u00e9"
int32 CONSTANT=5
bool[] bs
bool[2] fixed_bs
byte[] ys
char[3] cs
uint8[] u8s
uint8[4] fixed_u8s
int8[<=2] i8s
int16[3] i16s
uint16[<=2] u16s
int32[] i32s
uint32[2] u32s
int64[] i64s
uint64[<=3] u64s
float32[<=3] f32s
float32[] f32_list
float64[] ds
float64[2] fixed_ds
string[] ss
string[2] fixed_ss
string[<=2] bounded_ss
Inner inner
Inner[] inners
Inner[2] fixed_inners
Inner[<=2] bounded_inners
Empty empty
Empty[] empties
builtin_interfaces/Time stamp
================================================================================
MSG: test_msgs/Inner
int8 a
float64 x
string name
uint16[] v
Empty e
================================================================================
MSG: test_msgs/Empty
================================================================================
MSG: builtin_interfaces/Time
int32 sec
uint32 nanosec
"""

INT_RANGES = {"byte": (0, 255), "char": (-128, 127), "int8": (-128, 127), "uint8": (0, 255),
              "int16": (-2**15, 2**15 - 1), "uint16": (0, 2**16 - 1), "int32": (-2**31, 2**31 - 1),
              "uint32": (0, 2**32 - 1), "int64": (-2**63, 2**63 - 1), "uint64": (0, 2**64 - 1)}
SPECIAL = [math.nan, math.inf, -math.inf, -0.0, 0.0, 5e-324, -2.2250738585072014e-308, 1e-310]
SPECIAL32 = [math.nan, math.inf, -math.inf, -0.0, 1e-45, -1.1754942106924411e-38, 3.4028234663852886e38]


def _definition(type_name: str) -> str:
    return ALL_TYPES_TEXT if type_name == ALL_TYPES else message_definition(type_name)


def _specs(type_name: str):
    return cdr._msgdefs(type_name, _definition(type_name))


def _scalar(kind: str) -> st.SearchStrategy:
    if kind == "float64":
        return st.floats(allow_subnormal=True) | st.sampled_from(SPECIAL) | st.integers(-2**62, 2**62)
    if kind == "float32":
        return st.floats(width=32, allow_subnormal=True) | st.sampled_from(SPECIAL32) | st.integers(-2**24, 2**24)
    if kind == "bool":
        return st.booleans()
    if kind == "string":  # any code point but surrogates (not UTF-8): NUL, non-ASCII, astral
        return st.text(st.characters(blacklist_categories=("Cs",)), max_size=6)
    lo, hi = INT_RANGES[kind]
    return st.integers(lo, hi) | st.sampled_from([lo, hi]) | st.booleans()


def _message(specs, spec, depth: int = 0) -> st.SearchStrategy:
    """Dicts of ``spec``'s fields: each one missing (but a dict attribute's name), None or a value of
    its type's range; arrays of random length (shorter and longer than a fixed size or a bound too),
    arrays of primitives lists or tuples."""
    fields, required = {}, {}
    for field in spec.fields:
        ftype = field.type
        if ftype.is_primitive_type():
            item = _scalar(ftype.type)
        else:
            item = _message(specs, specs[f"{ftype.pkg_name}/{ftype.type}"], depth + 1)
        if ftype.is_array:
            longest = (ftype.array_size or 3) + 2 if depth < 2 else 2
            items = st.lists(item, max_size=longest)
            value = items if not ftype.is_primitive_type() else items | items.map(tuple)
        else:
            value = item
        # a missing `values` (a dict attribute's name) is mcap_ros2's dict method: test_inputs_left_to_mcap_ros2
        (required if hasattr(dict, field.name) else fields)[field.name] = st.none() | value
    return st.fixed_dictionaries(required, optional=fields)


def _canon_value(kind: str, value: Any) -> Any:
    """A value as mcap_ros2 writes it (coerced), comparable bit for bit (floats by their bytes)."""
    if kind == "float64":
        return struct.pack("<d", float(value))
    if kind == "float32":
        return struct.pack("<f", float(value))
    if kind == "bool":
        return bool(value)
    if kind == "string":
        return str(value)
    return int(value)


def _expected(specs, spec, message: Any) -> dict[str, Any]:
    """What decoding the bytes of ``message`` must give: defaults for missing fields and None,
    fixed arrays padded or cut, bounded ones cut."""
    message = message or {}
    out = {}
    for field in spec.fields:
        ftype, value = field.type, message.get(field.name)
        nested = None if ftype.is_primitive_type() else specs[f"{ftype.pkg_name}/{ftype.type}"]
        if ftype.is_array:
            items = list(value or [])
            if ftype.array_size is not None:
                items = items[:ftype.array_size]
                if not ftype.is_upper_bound:
                    items += [None] * (ftype.array_size - len(items))
            if nested is not None:
                out[field.name] = [_expected(specs, nested, item) for item in items]
            else:
                out[field.name] = [_canon_value(ftype.type, cdr._default(field) if v is None else v) for v in items]
        elif nested is not None:
            out[field.name] = _expected(specs, nested, value)
        else:
            out[field.name] = _canon_value(ftype.type, cdr._default(field) if value is None else value)
    return out


def _decoded(specs, spec, obj: Any) -> dict[str, Any]:
    out = {}
    for field in spec.fields:
        ftype, value = field.type, getattr(obj, field.name)
        nested = None if ftype.is_primitive_type() else specs[f"{ftype.pkg_name}/{ftype.type}"]
        if ftype.is_array:
            if nested is not None:
                out[field.name] = [_decoded(specs, nested, item) for item in value]
            else:
                out[field.name] = [_canon_value(ftype.type, v) for v in value]  # uint8[]: bytes, iterated
        elif nested is not None:
            out[field.name] = _decoded(specs, nested, value)
        else:
            out[field.name] = _canon_value(ftype.type, value)
    return out


def _check(type_name: str, message: dict[str, Any]) -> None:
    definition = _definition(type_name)
    theirs = cdr.reference(type_name, definition)(copy.deepcopy(message))  # mcap_ros2 pads lists in place
    strict, _ = cdr.generated(type_name, definition, True)
    assert strict(message) == theirs  # the generated code itself, no fallback
    data = cdr.encoder(type_name, definition)(message)
    assert data == theirs and data[:4] == b"\x00\x01\x00\x00"
    specs = _specs(type_name)
    decoded = generate_dynamic(type_name, definition)[type_name](data)
    assert _decoded(specs, specs[type_name], decoded) == _expected(specs, specs[type_name], message)


@pytest.mark.parametrize("type_name", sorted(COVERED | {ALL_TYPES}))
def test_generated_bytes_are_mcap_ros2s_and_decode_to_the_values(type_name):
    assert cdr.generated(type_name, _definition(type_name)) is not None  # generated, not left to mcap_ros2
    specs = _specs(type_name)

    @settings(max_examples=examples(250 if type_name == ALL_TYPES else 40), deadline=None,
              suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
    @given(_message(specs, specs[type_name]))
    def check(message):
        _check(type_name, message)

    check()


def test_every_type_the_project_writes_is_covered(tmp_path):
    """A type the log writer, the replay or the node's topic table gains must be added to COVERED."""
    path = tmp_path / "short.mcap"
    _write_run(path, mcap_log._encoder, 0.2)
    with open(path, "rb") as f:
        written = {schema.name for schema in make_reader(f).get_summary().schemas.values()}
    assert written and written <= COVERED
    assert KNOWN_TYPES <= COVERED
    assert {t.type for t in TOPICS} <= COVERED


def _write_run(path: Path, encoder, t_end: float, old_float64: bool = False) -> None:
    """A short section-3 lift logged by RunLog with ``encoder`` (type -> encoder function) in place
    of the log writer's; ``old_float64``: write_float64 as before it was made cheap (one write() each)."""
    scenario = SCENARIOS["paper_section3"]
    params = {**scenario.params, "discretization": "K1W1J1", "pedestal_model": "rfem"}
    sim = build_simulator(params)
    schedule = [(0.0, {name: 0.0 for name in INPUT_NAMES}), *((t, dict(v)) for t, v in scenario.schedule)]
    record = make_record("crane-sim run", sim, params, t_start=sim.t, planned_t_end=t_end, output_step=0.01,
                         commands=schedule, scenario="paper_section3")
    patch = pytest.MonkeyPatch()
    patch.setattr(mcap_log, "_encoder", encoder)
    if old_float64:
        def write_float64(self, names, t):
            for name, value in names:
                self.write(topic(name), FLOAT64, {"data": float(value)}, t)
        patch.setattr(McapLog, "write_float64", write_float64)
    try:
        log = RunLog(path, record, sim=sim)
        _, reached = run_in_slices(sim, t_end, 0.01, list(scenario.schedule), on_slice=log.write_rows,
                                   record_state=True)
        log.finish(reached)
    finally:
        patch.undo()


def test_a_run_log_is_bit_identical_to_mcap_ros2s():
    """The builders' messages of a short run (every type of the run log, every output, the commands):
    the log file written with the generated encoders is the file written with mcap_ros2's encoder and
    the former write_float64, byte for byte."""
    def theirs(type_name: str):
        return cdr.reference(type_name, message_definition(type_name))

    import tempfile
    with tempfile.TemporaryDirectory() as tmp:
        ours_path, theirs_path = Path(tmp) / "ours.mcap", Path(tmp) / "theirs.mcap"
        _write_run(ours_path, mcap_log._encoder, 0.6)
        _write_run(theirs_path, theirs, 0.6, old_float64=True)
        assert ours_path.read_bytes() == theirs_path.read_bytes()


def _same_or_both_refuse(type_name: str, message: Any) -> None:
    definition = _definition(type_name)
    try:
        theirs = cdr.reference(type_name, definition)(copy.deepcopy(message))
    except Exception as err:  # noqa: BLE001 - whatever mcap_ros2 raises, ours must raise the same
        with pytest.raises(type(err)):
            cdr.encoder(type_name, definition)(message)
        return
    assert cdr.encoder(type_name, definition)(message) == theirs


def test_inputs_left_to_mcap_ros2():
    """Inputs the generated code does not take go to mcap_ros2's encoder: its bytes (coerced) or its error."""
    import array

    import numpy as np
    marker = "visualization_msgs/msg/MarkerArray"
    cases = [
        (FLOAT64, SimpleNamespace(data=2.5)),  # not a dict
        (FLOAT64, {"data": "1.25"}), (FLOAT64, {"data": np.float32(0.1)}), (FLOAT64, {"data": "x"}),
        (FLOAT64, None), ("std_msgs/msg/Bool", {"data": np.bool_(True)}),
        ("rosgraph_msgs/msg/Clock", {"clock": {"sec": 1.9, "nanosec": True}}),  # floats in int fields
        ("rosgraph_msgs/msg/Clock", {"clock": {"sec": 2**31}}),  # out of int32's range: struct refuses
        ("rosgraph_msgs/msg/Clock", {"clock": SimpleNamespace(sec=3, nanosec=4)}),
        ("sensor_msgs/msg/JointState", {"name": ("a", 5, None), "position": [1, None, 2.5], "effort": np.ones(2)}),
        ("sensor_msgs/msg/JointState", {"position": "abc"}),
        ("diagnostic_msgs/msg/DiagnosticArray", {"status": [{"level": 1, "name": "n"}]}),  # `values` missing
        ("diagnostic_msgs/msg/DiagnosticArray", {"status": [{"level": b"\x01", "values": ()}]}),
        (marker, {"markers": ({"id": 1},)}),  # a tuple of messages
        (marker, {"markers": [None, {"texture": {"data": b"\x01\x02"}, "mesh_file": {"data": array.array("B", [3])}}]}),
        ("nav_msgs/msg/Odometry", {"pose": {"covariance": [None] * 36}, "twist": {"covariance": range(36)}}),
        (ALL_TYPES, {"u8s": b"abc", "fixed_u8s": bytearray(b"\x05"), "i8s": b"\x01", "fixed_inners": [{}, {}, {}]}),
        (ALL_TYPES, {"f": 1e300, "s": "\ud800"}),  # float32 overflow, a surrogate
    ]
    for type_name, message in cases:
        _same_or_both_refuse(type_name, message)


def test_unsupported_definitions_are_left_to_mcap_ros2():
    for text in ("wstring w\n", "float64[2] a [1.0, 2.0]\n", "Missing m\n"):
        assert cdr.generated("test_msgs/msg/X", text) is None
        assert cdr.encoder("test_msgs/msg/X", text) is cdr.reference("test_msgs/msg/X", text)


def test_write_float64_caches_the_channel_and_counts(tmp_path):
    with McapLog(tmp_path / "f.mcap") as log:
        log.write_float64([("a", 1.5), ("b", -0.0), ("a", math.nan)], 0.25)
        log.write(topic("a"), FLOAT64, {"data": 3.0}, 0.5)
        assert log.count == 4 and len(log._channels) == 2
    with open(tmp_path / "f.mcap", "rb") as f:
        got = [(c.topic, m.sequence, m.log_time, m.data) for _, c, m in make_reader(f).iter_messages()]
    assert [g[:3] for g in got] == [("/crane_sim/a", 0, 250_000_000), ("/crane_sim/b", 1, 250_000_000),
                                    ("/crane_sim/a", 2, 250_000_000), ("/crane_sim/a", 3, 500_000_000)]
    assert [g[3] for g in got] == [cdr.reference(FLOAT64, message_definition(FLOAT64))({"data": v})
                                   for v in (1.5, -0.0, math.nan, 3.0)]
