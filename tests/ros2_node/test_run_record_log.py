"""The run log and replay through the run record and the run's own simulator (issue 12): the log's
joint efforts and markers are the simulator's (``joint_efforts``, ``geometry``), its metadata is the
run record, and logs written before the run record are still re-simulated."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap.writer import Writer
from mcap_ros2.decoder import DecoderFactory

from crane_model.api.build import build_simulator
from crane_model.api.run_record import make_record
from crane_model.api.scenarios import SCENARIOS
from crane_model.api.slices import run_in_slices
from crane_model.errors import InputError
from crane_model.signals import INPUT_NAMES
from ros2_node.log_reader import LogError
from ros2_node.mcap_log import METADATA_NAME, RunLog, decode_metadata, element_frames, log_record, read_run_record
from ros2_node.replay import resimulate_log

T_END, STEP = 1.2, 0.01
SCENARIO = SCENARIOS["paper_section3"]  # base motion paper_eq33: the markers move with time


def _params(pedestal_model: str) -> dict:
    return {**SCENARIO.params, "discretization": "K1W1J1", "pedestal_model": pedestal_model}


def _logged_run(path: Path, pedestal_model: str):
    """The section-3 lift logged as ``crane-sim run`` will log it: RunLog(path, record, sim=sim)."""
    params = _params(pedestal_model)
    sim = build_simulator(params)
    schedule = [(0.0, {name: 0.0 for name in INPUT_NAMES}), *((t, dict(v)) for t, v in SCENARIO.schedule)]
    record = make_record("crane-sim run", sim, params, t_start=sim.t, planned_t_end=T_END, output_step=STEP,
                         commands=schedule, scenario="paper_section3")
    log = RunLog(path, record, sim=sim)
    states = []

    def write(rows, first):
        states.extend(rows["state"][first:])
        log.write_rows(rows, first)

    history, reached = run_in_slices(sim, T_END, STEP, list(SCENARIO.schedule), on_slice=write, record_state=True)
    log.finish(reached)
    return sim, record, history, np.array(states)


def _messages(path: Path, topic: str):
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        return [(message.log_time * 1e-9, decoded) for _, channel, message, decoded
                in reader.iter_decoded_messages() if channel.topic == topic]


@pytest.fixture(scope="module")
def equivalent(tmp_path_factory):
    path = tmp_path_factory.mktemp("equivalent") / "run.mcap"
    return (path, *_logged_run(path, "equivalent"))


def test_run_log_efforts_are_the_simulators_for_the_equivalent_pedestal(equivalent):
    """The run log computed efforts from the kernel's constant sde stiffness, the node from the
    workspace's (Table 1 at the state): for the equivalent pedestal the two differed."""
    path, sim, _, _, states = equivalent
    joints = _messages(path, "/crane_sim/joint_states")
    assert len(joints) == len(states) == round(T_END / STEP) + 1
    efforts = np.array([m.effort for _, m in joints])
    expected = np.array([sim.joint_efforts(y) for y in states])
    np.testing.assert_array_equal(efforts, expected)
    ns = sim.model.n_struct
    constant = -sim.model.kernel.sde_stiffness[:ns] * states[:, :ns]
    pedestal = [i for i, name in enumerate(sim.model.coordinate_names[:ns]) if "ped" in name.lower()] or [0]
    assert not np.allclose(efforts[1:, pedestal], constant[1:, pedestal], rtol=1e-6, atol=0.0), \
        "the equivalent pedestal's efforts are those of the constant stiffness: the test shows nothing"
    assert np.all(efforts[:, ns:] == 0.0)


def test_run_log_markers_are_the_geometry_at_each_rows_own_time(equivalent):
    """The markers of a row are the geometry of its state at its time (the base moves), although the
    simulator is at the end of the slice when the rows are written; the run is not disturbed."""
    path, sim, _, history, states = equivalent
    markers = _messages(path, "/crane_sim/markers")
    assert len(markers) == (len(states) + 9) // 10
    again = build_simulator(_params("equivalent"))
    for k, (t, msg) in enumerate(markers):
        row = 10 * k
        assert t == pytest.approx(history["time"][row], abs=1e-9)
        if row:
            again.advance(history["time"][row], hoist_speed_cmd=0.7)
        geo = again.geometry()
        # each element's line, in its own frame, from its origin to its children's: placed by the
        # element's pose of the geometry, its far ends are the children's origins
        elements, rotations, parents = geo["elements"], geo["element_rotation"], geo["element_parent"]
        structure = [m for m in msg.markers if m.ns == "structure"]
        names = element_frames(again.model)
        for marker in structure:
            b = names.index(marker.header.frame_id)
            tips = np.array([[p.x, p.y, p.z] for p in marker.points[1::2]]) @ rotations[b].T + elements[b]
            children = [elements[c] for c, p in enumerate(parents) if p == b]
            np.testing.assert_allclose(tips[:len(children)], np.array(children).reshape(-1, 3), atol=1e-6)
            assert marker.frame_locked
        assert len(structure) == len(names)  # every element has children or carries a rope point (apex, head)
        ropes = next(m for m in msg.markers if m.ns == "ropes")
        np.testing.assert_allclose([[p.x, p.y, p.z] for p in ropes.points],
                                   [geo[k] for k in ("drum", "apex", "head", "hook")], atol=1e-6)
        load = next(m for m in msg.markers if m.ns == "load")
        assert load.header.frame_id == "load"
    quiet = build_simulator(_params("equivalent"))
    plain = quiet.run(T_END, output_step=STEP, schedule=list(SCENARIO.schedule))
    for name in ("load_z", "hoist_rope_force", "pedestal_top_tilt", "slew_angle"):
        if name in plain:
            np.testing.assert_array_equal(history[name], plain[name])  # the log left the run alone


def test_run_log_metadata_is_the_run_record(equivalent):
    path, _, record, _, _ = equivalent
    with open(path, "rb") as f:
        first = next(iter(make_reader(f).iter_metadata()))
    assert first.name == METADATA_NAME and json.loads(first.metadata["complete"]) is False
    back = read_run_record(path)
    for name in ("source", "spec", "spec_digest", "parameters", "version", "t_start", "planned_t_end",
                 "output_step", "commands", "scenario"):
        assert getattr(back, name) == getattr(record, name), name
    assert back.parameters["pedestal_model"] == "equivalent" and back.parameters["internal_step"] == 0.001
    assert back.extra["complete"] is True and back.extra["t_end"] == pytest.approx(T_END)
    result = resimulate_log(path)
    assert result.ok and max(result.deviations.values()) == 0.0


def _rewrite_metadata(source: Path, target: Path, change) -> None:
    with open(source, "rb") as f_in, open(target, "wb") as f_out:
        reader = make_reader(f_in)
        writer = Writer(f_out)
        writer.start(profile="ros2", library="test")
        summary = reader.get_summary()
        schemas = {sid: writer.register_schema(s.name, s.encoding, s.data) for sid, s in summary.schemas.items()}
        channels = {cid: writer.register_channel(c.topic, c.message_encoding, schemas[c.schema_id], c.metadata)
                    for cid, c in summary.channels.items()}
        for record in reader.iter_metadata():
            writer.add_metadata(record.name, change(record.name, dict(record.metadata)))
        for _, channel, message in reader.iter_messages(log_time_order=False):
            writer.add_message(channels[channel.id], message.log_time, message.data, message.publish_time,
                               message.sequence)
        writer.finish()


def _as_older_node_log(name: str, fields: dict[str, str]) -> dict[str, str]:
    """The node's metadata before the run record: the model's parameters at the top level, the
    commands as `applied_schedule` in segments, no digest, no version."""
    if name != METADATA_NAME:
        return fields
    params = json.loads(fields["parameters"])
    old = {"source": json.dumps("crane_sim node"), "spec": fields["spec"], "complete": fields["complete"],
           "output_step": fields["output_step"],
           "discretization": json.dumps(params.pop("discretization")),
           "pedestal_model": json.dumps(params.pop("pedestal_model")), "parameters": json.dumps(params)}
    return old


def test_a_log_written_before_the_run_record_is_refused_by_name(equivalent, tmp_path):
    path, _, record, _, _ = equivalent
    commands = [[t, v] for t, v in record.commands]

    def older(name, fields):
        fields = _as_older_node_log(name, fields)
        if name == METADATA_NAME:  # the commands in two flushes' segments
            fields["applied_schedule"] = json.dumps(commands[:1])
        if name == "crane_sim_end":
            fields["applied_schedule"] = json.dumps(commands[1:])
        return fields

    old = tmp_path / "old.mcap"
    _rewrite_metadata(path, old, older)
    with pytest.raises(LogError, match="lacks `version`: a log written before the run record"):
        read_run_record(old)
    with pytest.raises(LogError, match="lacks `version`"):
        resimulate_log(old)  # never replayed without its commands


def test_bad_records_are_refused_naming_the_key(equivalent, tmp_path):
    path, *_ = equivalent

    def bad_digest(name, fields):
        return {**fields, "spec_digest": json.dumps("0" * 64)} if name == METADATA_NAME else fields

    tampered = tmp_path / "digest.mcap"
    _rewrite_metadata(path, tampered, bad_digest)
    with pytest.raises(LogError, match="`spec_digest`: not the digest of the log's spec"):
        resimulate_log(tampered)
    meta = decode_metadata([(METADATA_NAME, {"spec": "{}", "parameters": json.dumps({"lod_mass": 1}),
                                             "commands": json.dumps([[0.0, {"hoist": 1.0}]])})])
    with pytest.raises(LogError) as info:
        log_record(meta, "x.mcap")
    assert "`parameters.lod_mass`: unknown parameter" in str(info.value) and "`commands[0]`" in str(info.value)


def test_node_parameters_resolve_the_step_size_alias():
    from ros2_node.node import ALL_PARAMETERS, NODE_BY_NAME, core_parameters

    values = {sig.name: sig.default for sig in ALL_PARAMETERS}
    assert NODE_BY_NAME["step_size"].maximum == 0.1 and NODE_BY_NAME["step_size"].unit == "s"
    assert core_parameters(values)["internal_step"] == 0.001 and "step_size" not in core_parameters(values)
    assert core_parameters({**values, "internal_step": 0.0005})["internal_step"] == 0.0005
    changed = core_parameters({**values, "internal_step": 0.0005, "step_size": 0.0002})
    assert changed["internal_step"] == 0.0002 and "step_size" not in changed  # step_size replaces it
    sim = build_simulator({**changed, "load_start": "hanging", "base_motion": "none", "discretization": "K0W0J0"})
    assert sim.internal_step == 0.0002
    with pytest.raises(InputError, match="`step_size`: unknown parameter"):
        build_simulator({"step_size": 0.0002})  # the node's name, resolved by the node, not the core's
    record = make_record("crane_sim node", sim, changed)
    assert "step_size" not in record.parameters and record.parameters["internal_step"] == 0.0002
