"""One case of a sweep, the whole chain: sea realisation, vessel responses, the crane in that sea, the
lift and the standards' coefficients."""

from __future__ import annotations

import dataclasses
import math
import tomllib
from pathlib import Path

import numpy as np
import pytest

import crane_model as cm
from crane_model.api.build import model_for
from crane_model.apps.sweep.case import (
    LIFT_OFF_CLEARANCE,
    _lift_geometry,
    _tip_point,
    _vessel_motion,
    relative_significant_velocity,
    run_case,
    significant_velocity,
)
from crane_model.apps.sweep.sweep_file import Vessel, expand_cases, parse_sweep
from crane_model.sea import standards
from crane_model.sea.lift import run_lift
from crane_model.sea.vessel import Raos, write_raos_csv
from crane_model.sea.waves import Sea, WaveComponents, realise

# the example sweeps' sea, geometry (alongside, the foot at {0}'s origin) and criteria
DEMO_SWEEP = Path(__file__).resolve().parents[4] / "examples" / "sweeps" / "demo.toml"


def _cases(hs: float, seeds: list[int]) -> list:
    data = {key: value for key, value in tomllib.loads(DEMO_SWEEP.read_text()).items() if key != "sweep"}
    data["sweep"] = {"discretization": "K0W0J0", "duration": 20.0, "hoist_start": 3.0, "hook_speed": 0.5,
                     "seeds": seeds, "n_components": 32,
                     "grid": {"hs": [hs], "tp": [8.0], "heading_deg": [240.0], "load_mass": [10000.0]}}
    return expand_cases(parse_sweep(data))


def _sea_simulator(case):
    waves = realise(Sea(hs=case.hs, tp=case.tp, heading=math.radians(case.heading_deg)), case.duration,
                    case.n_components, case.seed)
    spec = cm.load_spec()
    spec = dataclasses.replace(spec, deck=dataclasses.replace(spec.deck, height=-2.5))  # the geometry's deck
    model = cm.with_sea(model_for(spec, case.discretization), waves.omega, waves.phase,
                        _vessel_motion(case.crane_vessel, waves), _vessel_motion(case.supply_vessel, waves))
    return cm.Simulator(model, load_start="deck", base_motion="none", hoist_drive="torque", internal_step=0.0)


def test_a_lift_in_a_sea_of_hs_0_is_the_still_water_lift():
    (case,) = _cases(0.0, [3])
    spec = cm.load_spec()
    spec = dataclasses.replace(spec, deck=dataclasses.replace(spec.deck, height=-2.5))
    still = cm.Simulator(model_for(spec, "K0W0J0"), load_start="deck", base_motion="none",
                         hoist_drive="torque", internal_step=0.0)
    kwargs = dict(hoist_start=case.hoist_start, hook_speed=case.hook_speed, duration=case.duration)
    calm, calm_metrics = run_lift(_sea_simulator(case), **kwargs)
    flat, flat_metrics = run_lift(still, **kwargs)
    assert all(np.array_equal(calm[name], flat[name]) for name in flat), "a still sea moved something"
    assert dataclasses.asdict(calm_metrics) == pytest.approx(dataclasses.asdict(flat_metrics), nan_ok=True)


def test_the_same_seed_gives_the_same_row_and_another_seed_another():
    first, second = _cases(2.0, [5, 6])
    rows = [run_case(first), run_case(first), run_case(second)]
    for row in rows:
        row.pop("wall_time")
    assert rows[0] == rows[1] or all(
        (a == b) or (isinstance(a, float) and math.isnan(a) and math.isnan(b))
        for a, b in zip(rows[0].values(), rows[1].values(), strict=True))
    assert rows[0]["peak_eta"] != rows[2]["peak_eta"]


def test_a_lift_in_a_sea_lifts_off_and_the_standards_bound_it():
    (case,) = _cases(2.0, [1])
    row = run_case(case)
    assert row["error"] is None, row["error"]
    # (taut from hoist_start on: the PSV's aft deck, heaving and pitching, may drop the 0.5 m of slack before
    # the hoist starts, as it does with this seed)
    assert row["lifted"] and row["rope_taut_time"] >= case.hoist_start and row["lift_off_time"] >= row["rope_taut_time"]
    assert 1.0 < row["peak_eta"] < 3.0
    # EN 13852-1: psi = 1 + v_R sqrt(C / (g W)) with W = m g the hook load (N), v_R = v_H + sqrt(V_D^2 + V_C^2),
    # V_D = 6 Hs / (Hs + 8) = 1.2 m/s
    v_d = 6.0 * case.hs / (case.hs + 8.0)
    v_r = case.hook_speed + math.hypot(v_d, row["crane_tip_velocity"])
    psi = 1.0 + v_r * math.sqrt(row["hook_stiffness"] / (9.81 * 9.81 * case.load_mass))
    assert row["psi_en13852"] == pytest.approx(psi, rel=1e-3)  # g of the standard (9.81) vs the spec's
    assert row["crane_tip_velocity"] > 0.0  # the crane barge moves in this sea
    # the reference crane reeves 2 falls: K_H = 0.28 (Table B.4, multiple falls), not the single fall's 0.50
    assert row["falls"] == 2
    assert row["v_hook_required_en13852"] == pytest.approx(0.28 * math.hypot(v_d, row["crane_tip_velocity"]),
                                                           rel=1e-12)
    assert row["v_hook_required_simulated"] == pytest.approx(0.28 * row["v_rel_significant"], rel=1e-12)
    # API Spec 2C at Hs 2 m = 6.56168 ft (> 6 ft): 0.067 (6.56168 + 3.3) ft/s = 0.660733 ft/s = 0.201391 m/s
    assert row["v_hook_required_api2c"] == pytest.approx(0.201391, abs=2e-6)
    assert row["v_hook_required_dnv"] is None  # DNV-ST-0378 gives none (standards module docstring)
    # DNV: v_r = max(0.25, 0.3) + sqrt(V_D^2 + V_C^2), the 1.3 floor not reached
    v_r_dnv = 0.3 + math.hypot(v_d, row["crane_tip_velocity"])
    assert row["dnv_dynamic_factor"] == pytest.approx(
        1.0 + v_r_dnv * math.sqrt(row["hook_stiffness"] / (9.81 * 9.81 * case.load_mass)), rel=1e-12)
    assert 0.0 < row["v_rel_significant"] < 5.0


def _synthetic(tmp_path, name: str, dof: int, amplitude: float, phase: float = 0.0) -> str:
    """An RAO table with one motion only: ``dof`` (0-5) at ``amplitude`` (m/m or rad/m) and ``phase`` (rad) at
    every frequency from 0.2 to 2 rad/s and every heading, the reference point at the vessel's origin."""
    omega = np.linspace(0.2, 2.0, 10)
    amp = np.zeros((6, omega.size, 1))
    ph = np.zeros_like(amp)
    amp[dof], ph[dof] = amplitude, phase
    path = tmp_path / f"{name}.csv"
    write_raos_csv(Raos(omega, [0.0], amp, ph, np.zeros(3), name), path)
    return str(path)


WAVES = WaveComponents(omega=np.array([0.5, 0.8, 1.1]), amplitude=np.array([0.3, 0.2, 0.1]),
                       phase=np.array([0.0, 1.0, 2.0]), heading=np.full(3, math.pi))


def _closed_form(per_metre: float) -> float:
    """2 sigma of the velocity of a point moving sum_i per_metre a_i cos(omega_i t + ...): sigma^2 =
    sum_i omega_i^2 (per_metre a_i)^2 / 2."""
    return 2.0 * math.sqrt(sum(w**2 * (per_metre * a) ** 2 / 2.0 for w, a in zip(WAVES.omega, WAVES.amplitude,
                                                                                  strict=True)))


@pytest.mark.parametrize("heading_deg, dof", [(0.0, 4), (90.0, 3)], ids=["pitch, boom along x", "roll, boom abeam"])
def test_the_crane_tip_velocity_is_the_boom_tips_with_rotations(tmp_path, heading_deg, dof):
    """A crane vessel that only pitches (0.02 rad/m, boom along its x axis) or only rolls (heading 90 deg: the
    boom along {0}'s x is along the vessel's -y): the boom tip, 53.6 m out and 64.4 m up from the foot, heaves
    by 0.02 * 53.6 m per m of wave (the lever's horizontal arm), so V_C = 2 sqrt(sum omega^2 (0.02 * 53.6
    a)^2 / 2); the pedestal foot itself, on the rotation centre, does not heave (the old V_C: 0).  Tolerance
    1e-9 relative: the same sum in another order, and the CSV's 6 digits of 0.02 are exact."""
    vessel = Vessel(_synthetic(tmp_path, f"rot{dof}", dof, 0.02), heading_deg=heading_deg)
    head = (53.6, 0.0, 64.4)
    tip = _vessel_motion(vessel, WAVES, point=_tip_point(vessel, head))
    assert significant_velocity(tip[:, 2], WAVES.omega) == pytest.approx(_closed_form(0.02 * 53.6), rel=1e-9)
    assert significant_velocity(_vessel_motion(vessel, WAVES)[:, 2], WAVES.omega) == 0.0


def test_the_relative_velocity_is_of_the_relative_motion(tmp_path):
    """Two vessels heaving 0.8 m/m at one place: in phase the landing spot and the boom tip move together
    (v_rel = 0, where adding the variances would give sqrt 2 times one's); in antiphase twice one's
    (2 * 0.8 per m); a quarter period apart sqrt(2) * 0.8 per m (|1 - i| = sqrt 2)."""
    crane = Vessel(_synthetic(tmp_path, "heave0", 2, 0.8))
    tip = _vessel_motion(crane, WAVES)
    for phase, factor in ((0.0, 0.0), (math.pi, 2.0), (math.pi / 2, math.sqrt(2.0))):
        supply = Vessel(_synthetic(tmp_path, f"heave{phase:.3f}", 2, 0.8, phase))
        landing = _vessel_motion(supply, WAVES)
        assert relative_significant_velocity(landing, tip, WAVES.omega) == pytest.approx(
            _closed_form(factor * 0.8), rel=1e-5, abs=1e-12)  # the CSV's phase in 4 decimals of a degree


def test_the_hook_stiffness_is_taken_at_the_lift_off_geometry():
    """Issue 22 (defect 5): with the reference crane's deck (-25 m in {0}) and K1W1J1 the hook hangs 89.4 m
    below the head at lift-off, where C is about 20 % lower than with the hook 30 m below the head (the old
    C): the longer fall is softer.  C is taken LIFT_OFF_CLEARANCE (0.5 m, about 0.03 % in C) above the deck."""
    geometry = _lift_geometry(None, "K1W1J1", 10000.0, -25.0)
    assert geometry.hanging_length == pytest.approx(geometry.head[2] + 25.0 - LIFT_OFF_CLEARANCE, abs=1e-9)
    assert geometry.hanging_length == pytest.approx(88.9, abs=0.1)
    hanging = cm.Simulator(model_for(cm.load_spec(), "K1W1J1"), load_start="hanging", base_motion="none",
                           hoist_drive="torque", load_mass=10000.0, hanging_rope_length=30.0)
    old = standards.hook_stiffness(hanging)
    assert 0.75 < geometry.stiffness / old < 0.85
    assert geometry.falls == 2
    # and the example sweeps' deck (-2.5 m): 66.4 m of fall, between the two
    near = _lift_geometry(None, "K1W1J1", 10000.0, -2.5)
    assert near.hanging_length == pytest.approx(near.head[2] + 2.5 - LIFT_OFF_CLEARANCE, abs=1e-9)
    assert geometry.stiffness < near.stiffness < old


def test_the_case_lifts_from_the_deck_its_geometry_gives():
    """In a still sea (Hs 0) run_case's lift is the still-water lift from the deck at -2.5 m in {0}
    (PSV freeboard 1.5 m - barge freeboard 4 m), not from the reference crane's -25 m: the longer fall of
    the -25 m deck is softer, so its peak eta differs."""
    (case,) = _cases(0.0, [3])
    row = run_case(case)
    assert row["error"] is None, row["error"]
    kwargs = dict(hoist_start=case.hoist_start, hook_speed=case.hook_speed, duration=case.duration,
                  output_step=case.output_step)
    peaks = {}
    for height in (-2.5, -25.0):
        spec = cm.load_spec()
        spec = dataclasses.replace(spec, deck=dataclasses.replace(spec.deck, height=height))
        still = cm.Simulator(model_for(spec, case.discretization), load_start="deck", base_motion="none",
                             hoist_drive="torque", load_mass=case.load_mass, internal_step=0.0)
        peaks[height] = dataclasses.asdict(run_lift(still, **kwargs)[1])
    assert row["peak_eta"] == pytest.approx(peaks[-2.5]["peak_eta"], rel=1e-12)
    assert row["lift_off_time"] == pytest.approx(peaks[-2.5]["lift_off_time"], rel=1e-12)
    assert abs(peaks[-25.0]["peak_eta"] - peaks[-2.5]["peak_eta"]) > 1e-6
