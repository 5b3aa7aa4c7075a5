"""Newton's static initial state (section 2.4)."""

import numpy as np
import pytest

import crane_model as cm
from crane_model.kernels.layout import Scal


@pytest.mark.parametrize("name,load_start", [("K3W3J3", "hanging"), ("K1W1J1", "deck"), ("K0W0J0", "hanging")])
def test_released_static_state_stays_still(name, load_start):
    model = cm.compile_model(cm.load_spec(), name)
    sim = cm.Simulator(model, load_start=load_start, base_motion="none", hoist_drive="kinematic")
    start = sim.outputs()
    hist = sim.run(2.0, output_step=0.01)
    speed = np.sqrt(hist["load_vx"] ** 2 + hist["load_vy"] ** 2 + hist["load_vz"] ** 2)
    assert speed.max() < 1e-5
    assert abs(hist["boom_luff_angle"][-1] - start["boom_luff_angle"]) < 1e-9
    assert np.abs(sim.y[model.nq :]).max() < 1e-5


def test_static_state_meets_its_targets():
    model = cm.compile_model(cm.load_spec(), "K2W2J2")
    sim = cm.Simulator(model, load_start="hanging", hanging_rope_length=25.0, initial_boom_angle=0.6,
                       base_motion="none")
    out = sim.outputs()
    head = np.array([out["boom_head_x"], out["boom_head_y"], out["boom_head_z"]])
    hook = np.array([out["load_x"], out["load_y"], out["load_z"]])
    assert np.linalg.norm(head - hook) == pytest.approx(25.0, abs=1e-9)
    assert out["boom_luff_angle"] == pytest.approx(0.6, abs=1e-12)


def test_deck_start_has_the_requested_slack():
    spec = cm.load_spec()
    model = cm.compile_model(spec, "K1W1J1")
    sim = cm.Simulator(model, load_start="deck", rope_slack=0.75, base_motion="none")
    out = sim.outputs()
    assert out["load_on_deck"] and out["hoist_rope_force"] == 0.0
    # the load rests on the deck contact spring with its weight
    assert out["load_z"] == pytest.approx(spec.deck.height - 1e4 * 9.81 / spec.deck.stiffness, abs=1e-9)
    assert sim.data.scal[Scal.HOIST_ELONGATION] == pytest.approx(-0.75, abs=1e-9)  # hoist rope elongation


def test_moving_base_start_is_quasi_static():
    """With the base accelerating at t0 the structure starts at rest relative to it: no start transient."""
    model = cm.compile_model(cm.load_spec(), "K2W2J2")
    sim = cm.Simulator(model, load_start="hanging", base_motion="paper_eq33", hoist_drive="kinematic")
    y0 = sim.y
    sim.advance(0.05)
    # relative flexible coordinates barely move in 50 ms (a jump start would move them ~1e-4)
    assert np.abs(sim.y[: model.n_struct] - y0[: model.n_struct]).max() < 2e-6


DECK_AMPLITUDE, DECK_OMEGA = 1.0, 0.785  # m, rad/s: a supply vessel heaving +-1 m at an 8 s period


def _heaving_deck_spec(tmp_path, phase: float, extra: str = ""):
    path = tmp_path / f"deck_{phase:.6f}.toml"
    heave = f'{{dof = "z", amplitude = {DECK_AMPLITUDE!r}, omega = {DECK_OMEGA!r}, phase = {phase!r}}}'
    path.write_text(f"[deck_motion]\nharmonics = [{heave}{extra}]\n")
    return cm.load_spec(path)


# phases that put the deck below its nominal height at t = 0 failed with a singular Jacobian
# (-pi/2, -0.1, 3.3), plus seeded random ones: with random wave phases half of all lifts start there
DECK_PHASES = [-np.pi / 2, -0.1, 3.3, 0.0, np.pi / 2, *np.random.default_rng(7).uniform(-np.pi, np.pi, 3).tolist()]


@pytest.mark.parametrize("name", ["K0W0J0", "K1W1J1"])
@pytest.mark.parametrize("phase", DECK_PHASES)
def test_load_starts_on_a_heaving_deck_at_any_phase(tmp_path, name, phase):
    spec = _heaving_deck_spec(tmp_path, phase)
    model = cm.compile_model(spec, name)
    mass = 10000.0
    sim = cm.Simulator(model, load_start="deck", rope_slack=0.75, base_motion="none", load_mass=mass)
    out = sim.outputs()
    deck_z = spec.deck.height + DECK_AMPLITUDE * np.sin(phase)
    deck_vz = DECK_AMPLITUDE * DECK_OMEGA * np.cos(phase)
    deck_az = -DECK_AMPLITUDE * DECK_OMEGA**2 * np.sin(phase)
    # resting on the deck where it is at t = 0: the contact spring carries m (g + a_deck)
    assert out["load_on_deck"] and out["hoist_rope_force"] == 0.0
    assert out["load_z"] == pytest.approx(deck_z - mass * (9.81 + deck_az) / spec.deck.stiffness, abs=1e-9)
    assert out["load_vz"] == pytest.approx(deck_vz, abs=1e-9)
    assert out["load_az"] == pytest.approx(deck_az, abs=1e-6)
    assert sim.data.scal[Scal.HOIST_ELONGATION] == pytest.approx(-0.75, abs=1e-9)  # the slack asked for
    # and it rides the deck from there: no start transient
    hist = sim.run(0.5, output_step=0.01)
    deck_later = spec.deck.height + DECK_AMPLITUDE * np.sin(DECK_OMEGA * hist["time"] + phase)
    assert np.all(hist["load_on_deck"] == 1.0)
    assert np.max(np.abs(hist["load_z"] - deck_later + mass * 9.81 / spec.deck.stiffness)) < 2e-3


TILT = ', {dof = "roll", amplitude = 0.05, omega = 0.6, phase = -1.0}, {dof = "pitch", amplitude = 0.03, ' \
       'omega = 0.9, phase = 2.0}'


@pytest.mark.parametrize("tilt", ["", TILT], ids=["heave", "heave-roll-pitch"])
@pytest.mark.parametrize("start_time", [0.0, 2.0, 5.0, 9.3])
def test_deck_start_succeeds_at_any_phase_of_a_rolling_deck_and_heaving_base(tmp_path, start_time, tilt):
    """Deck heave (and roll and pitch) and the base heave of eq. (33) at whatever phase the start time gives
    (the deck is below its nominal height at 0 and 5 s)."""
    spec = _heaving_deck_spec(tmp_path, -0.4, tilt)
    model = cm.compile_model(spec, "K1W1J1")
    sim = cm.Simulator(model, load_start="deck", base_motion="paper_eq33", start_time=start_time)
    assert sim.t == start_time
    out = sim.outputs()
    assert out["load_on_deck"] and out["hoist_rope_force"] == 0.0
    assert sim.data.scal[Scal.HOIST_ELONGATION] == pytest.approx(-0.75, abs=1e-9)
    hist = sim.run(start_time + 0.3, output_step=0.01)
    assert np.all(hist["load_on_deck"] == 1.0)


def test_the_shipped_heaving_vessel_example_starts_on_its_sinking_deck():
    """examples/specs/heaving_supply_vessel.toml (make demo) starts with the deck below its mean height."""
    from pathlib import Path

    spec = cm.load_spec(Path(__file__).resolve().parents[2] / "examples" / "specs" / "heaving_supply_vessel.toml")
    heave = next(h for h in spec.deck_motion.harmonics if h.dof == "z")
    assert heave.amplitude * np.sin(heave.phase) < -0.5 and np.cos(heave.phase) < 0  # below, and sinking
    sim = cm.Simulator(cm.compile_model(spec, "K1W1J1"), load_start="deck")
    out = sim.outputs()
    assert out["load_on_deck"] and out["load_vz"] < 0
