"""The paper's cases: the plan, the section-3 lift's physics (lift-off, snatch, hook speed against
the motor characteristic) and Table 1 as the report shows it."""

from __future__ import annotations

import math

import numpy as np
import pytest

import crane_model as cm
from crane_model.apps.paper.cases import (
    ALL_FLEXIBLE,
    CONVERGENCE_SERIES,
    ONE_FLEXIBLE,
    SECTION3,
    SECTION4,
    SECTION4_CASES,
    Job,
    convergence_case,
    plan,
    run_job,
)
from crane_model.apps.paper.metrics import HOOK_SPEED_DELAY
from crane_model.apps.paper.tables import table1_rows


def test_convergence_case_names():
    assert convergence_case("pedestal", 4) == "K4W0J0"
    assert convergence_case("frame", 2) == "K0W2J0"
    assert convergence_case("boom", 7) == "K0W0J7"
    assert convergence_case("all", 10) == "K10W10J10"


def test_plan_runs_every_case_once():
    jobs = plan()
    keys = [j.key for j in jobs]
    assert len(keys) == len(set(keys))
    s3 = {j.discretization: j for j in jobs if j.scenario == SECTION3}
    # figure cases keep their history; convergence cases compute modes; shared ones do both
    for case in (*ALL_FLEXIBLE, *(c for g in ONE_FLEXIBLE.values() for c in g)):
        assert s3[case].keep_history
    for series in CONVERGENCE_SERIES:
        for n in range(11):
            assert s3[convergence_case(series, n)].modes
    assert s3["K0W0J0"].keep_history and s3["K0W0J0"].modes
    assert not s3["K7W7J7"].keep_history
    # the 41 convergence cases (K0W0J0 and 10 per series) include all 13 figure cases
    assert len(s3) == 41
    s4 = {(j.discretization, j.pedestal_model) for j in jobs if j.scenario == SECTION4}
    assert s4 == set(SECTION4_CASES.values())
    costs = [j.cost() for j in jobs]
    assert costs == sorted(costs, reverse=True)
    assert jobs[0].discretization == "K10W10J10"
    assert {j.scenario for j in plan(["section4"])} == {SECTION4}
    assert len(plan(["convergence"], max_sdes=2)) == 4 * 2 + 1


def motor_hook_speed(spec: cm.CraneSpec, load_mass: float) -> float:
    """Hook speed relative to the boom head in the steady lift, from the motor characteristic and
    eq. (27) alone: the motor runs where its torque carries the load, M(w) = m g r / n, and the
    stretch T L0 / (E F) of the rope shortens as the drum reels in, adding T / (E F) of the rope speed."""
    h, rope = spec.hoist, spec.hoist_rope
    n, r, g = rope.reeving, h.drum_radius, spec.environment.gravity
    w_n = n * 0.7 / r
    w_0 = h.no_load_speed_ratio * w_n
    m_n = h.torque_margin * h.rated_load * g / n * r
    tension = load_mass * g / n
    w = w_0 - (w_0 - w_n) * tension * r / m_n
    return r * w / n * (1 + tension / (rope.youngs_modulus * rope.area))


@pytest.mark.parametrize("case", ["K0W0J0", "K3W3J3"])
def test_section3_lift(case):
    spec = cm.load_spec()
    result = run_job(Job(SECTION3, case, keep_history=True), spec)
    assert result.error is None
    m, h = result.metrics, result.history
    t = h["time"]
    eta = h["dynamic_coefficient"]
    # the rope tightens first (the 0.75 m of slack, and the base sinking from the crest of eq. (33) pays out
    # more), then the load leaves the deck
    assert 2.0 < m["rope_taut_time"] < m["lift_off_time"] < 5.0
    lift = m["lift_off_time"]
    on_deck = h["load_on_deck"] >= 0.5
    assert on_deck[t < lift].all() and not on_deck[t >= lift].any()
    # when the deck lets go, the rope carries (nearly) the weight; the snatch overshoots it
    i_lift = np.searchsorted(t, lift)
    assert eta[i_lift] > 0.95
    assert 1.1 < m["peak_eta"] < 1.5
    assert lift < m["peak_eta_time"] < lift + 1.0
    # then eta settles back toward 1, oscillating about it: the heave of eq. (33) keeps it swinging by ~0.1
    after = t > lift + 5.0
    assert abs(np.mean(eta[after]) - 1.0) < 0.02
    crossings = np.count_nonzero(np.diff(np.sign(eta[after] - 1.0)) != 0)
    assert crossings >= 10
    assert np.max(np.abs(eta[t > t[-1] - 10.0] - 1.0)) < 0.5 * (m["peak_eta"] - 1.0)
    # the hook rises at the motor's steady speed (~0.7 m/s); measured 0.71021 against 0.71012
    assert t[-1] - (lift + HOOK_SPEED_DELAY) > 30.0
    assert m["hook_speed"] == pytest.approx(motor_hook_speed(spec, 10000.0), rel=1e-3)
    assert result.internal_step == pytest.approx(1e-3)


def test_table1_as_in_the_report():
    rows = table1_rows(cm.load_spec())
    assert [r["no"] for r in rows] == list(range(1, 21))
    for r in rows:
        assert round(r["phi_deg"], 2) == r["phi_deg_printed"]
        # the printed stiffness (3 significant figures, kN m/rad) from phi rounded to 0.01 deg
        assert float(f"{r['c_as_printed'] / 1e3:.3g}") == pytest.approx(r["c_printed"] / 1e3, rel=1e-12)
        assert r["c"] == pytest.approx(r["M_k"] / math.radians(r["phi_deg"]))
    for r in rows[4:]:
        assert abs(r["l10_rel"]) < 4.1e-4  # rows 5-20 within 0.04 %
    assert rows[0]["l10_rel"] == pytest.approx(-0.0075, abs=5e-4)  # dU_z printed to two figures


def test_a_run_that_stops_keeps_its_history(monkeypatch):
    """A StepError in one case is reported with the rows computed so far, not raised."""
    import crane_model.apps.paper.cases as cases
    from crane_model.errors import StepError

    real_run = cases._run

    def stopping(model, scenario, progress):
        sim, hist = real_run(model, scenario, progress)
        part = {k: v[:500] for k, v in hist.items()}
        raise StepError(4.99, "test: stopped on purpose", history=part)

    monkeypatch.setattr(cases, "_run", stopping)
    result = run_job(Job(SECTION3, "K0W0J0"), cm.load_spec())
    assert result.error == "integration stopped at t = 4.99 s: test: stopped on purpose"
    assert len(result.history["time"]) == 500  # kept although the job did not ask for it
    assert result.metrics["lift_off_time"] == pytest.approx(3.17, abs=0.05)
    assert math.isnan(result.internal_step)
