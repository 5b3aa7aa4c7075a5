"""The cell verdict on synthetic rows (the public path: rows in, verdict out), each gate checked against
an independent value (scipy's Gumbel fit and exact binomial interval, hand-set leads and speeds)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.stats import binomtest, gumbel_r

from crane_model.apps.sweep import operability as op
from crane_model.apps.sweep.operability import METHOD, method, operability
from crane_model.apps.sweep.sweep_file import Criteria

CRITERIA = Criteria(design_dynamic_coefficient=1.3, max_offlead_deg=6.0, max_sidelead_deg=3.0, alpha=1.0)
N = 30  # 0 events in 30 lifts: upper bound 1 - 0.1^(1/30) = 0.074 <= 0.1, so the event gates can pass


def rows(hs=1.0, tp=6.0, *, n=N, mu=1.1, beta=0.01, **columns):
    """n lifts of one cell; peak eta a Gumbel(mu, beta) sample (fixed seed); every other column a
    constant, or a function of the seed when given as a callable."""
    eta = np.random.default_rng(round(hs * 100 + tp)).gumbel(mu, beta, n)
    base = {"recontacted": False, "recontacts": 0, "slacked": False, "slack_events": 0,
            "min_tension_fraction": 0.6, "max_offlead_deg": 1.0, "max_sidelead_deg": 1.0, "lift_off_time": 5.0,
            "v_hook_required_en13852": 0.3, "v_hook_required_dnv": 0.35, "v_hook_required_api2c": 0.2,
            "psi_en13852": 1.4, "dnv_dynamic_factor": 1.5}
    base.update(columns)
    out = []
    for s in range(n):
        row = {"hs": hs, "tp": tp, "heading_deg": 180.0, "load_mass": 1e4, "hook_speed": 0.5, "seed": s,
               "peak_eta": float(eta[s]), "error": None}
        row.update({k: (v(s) if callable(v) else v) for k, v in base.items()})
        out.append(row)
    return out


def verdict(data, criteria=CRITERIA):
    (cell,) = operability(data, criteria)
    return cell


def test_a_good_cell_is_operable_and_every_contract_column_is_there():
    cell = verdict(rows())
    assert cell["operable"] and cell["limiting"] == "" and cell["failed"] == "" and cell["undecided"] == ""
    assert cell["decided"] and cell["seeds"] == N
    contract = ("hs tp heading_deg load_mass hook_speed seeds eta_mean eta_mpm eta_max eta_characteristic "
                "eta_characteristic_upper p_recontact p_recontact_upper p_slack p_slack_upper p_low_tension "
                "p_low_tension_upper v_hook_required max_offlead_deg max_sidelead_deg psi_en13852 "
                "dnv_dynamic_factor operable limiting").split()
    assert list(cell)[:len(contract)] == contract


def test_a_lead_in_radians_worth_is_compared_in_degrees():
    """Regression (defect 1): a 0.2 rad (11.46 deg) offlead in every lift against a 6 deg limit came out
    operable (0.2 compared with 6).  Now the row carries degrees and 30 of 30 lifts above the limit is a
    decided failure (lower bound 0.1^(1/30) = 0.926 > 0.1)."""
    cell = verdict(rows(max_offlead_deg=math.degrees(0.2)))
    assert not cell["operable"] and cell["limiting"] == "O" and cell["failed"] == "O"
    assert cell["max_offlead_deg"] == pytest.approx(11.459, abs=1e-3)
    assert cell["n_offlead"] == N and cell["p_offlead_lower"] == pytest.approx(0.1 ** (1 / N), rel=1e-9)
    side = verdict(rows(max_sidelead_deg=math.degrees(0.2)))
    assert side["limiting"] == "L" and side["failed"] == "L"


def test_a_negative_lead_is_not_lost_beside_a_positive_one():
    """Regression (defect 1): the signed max dropped -28.6 deg beside +0.6 deg.  Its absolute value is
    the cell's largest lead, it counts as an event, and 1 in 30 cannot prove P <= 0.1 (upper bound
    0.123 at 0.9): the cell is undecided, not operable."""
    cell = verdict(rows(max_offlead_deg=lambda s: -28.6 if s == 3 else 0.6))
    assert cell["max_offlead_deg"] == 28.6 and cell["n_offlead"] == 1
    assert not cell["operable"] and cell["limiting"] == "U" and cell["undecided"] == "O"
    assert cell["p_offlead_upper"] == pytest.approx(
        binomtest(1, N, alternative="less").proportion_ci(0.9, method="exact").high, rel=1e-9)


def test_the_eta_gate_uses_the_characteristic_value_bound_not_the_mpm():
    """Regression (defect 2): the issue's Hs 3 / Tp 8 cell: an MPM below 1.6 while the fitted 90 %
    value is above it.  Gumbel(1.45, 0.08) has the 90 % value 1.45 + 0.08 * 2.2504 = 1.630 > 1.6; the MPM
    gate passed it; from 4 seeds it is undecided and from 200 a decided failure."""
    limit = Criteria(1.6, 6.0, 3.0)
    few = verdict(rows(n=4, mu=1.45, beta=0.08), limit)
    assert few["eta_mpm"] < 1.6 and not few["operable"] and "E" in few["undecided"] + few["failed"]
    many = verdict(rows(n=200, mu=1.45, beta=0.08), limit)
    assert many["failed"] == "E" and many["eta_characteristic_lower"] > 1.6
    # the reported values are scipy's fit of the same peaks
    x = [r["peak_eta"] for r in rows(n=200, mu=1.45, beta=0.08)]
    loc, scale = gumbel_r.fit(x)
    assert many["eta_mpm"] == pytest.approx(loc, rel=1e-12)
    assert many["eta_characteristic"] == pytest.approx(gumbel_r.ppf(0.9, loc, scale), rel=1e-12)
    assert many["eta_max"] == max(x) and many["eta_mean"] == pytest.approx(np.mean(x))
    assert many["eta_characteristic_lower"] < many["eta_characteristic"] < many["eta_characteristic_upper"]


def test_alpha_and_the_quantile_tighten_the_eta_gate():
    assert verdict(rows())["operable"]
    assert verdict(rows(), Criteria(1.3, 6.0, 3.0, alpha=1.25))["failed"] == "E"  # limit 1.04 < mu 1.1
    cell = verdict(rows(mu=1.2, beta=0.02))  # q 0.9: 1.245 (pass); q 0.999: 1.338 (above 1.3)
    assert cell["operable"]
    assert "E" in verdict(rows(mu=1.2, beta=0.02), Criteria(1.3, 6.0, 3.0, characteristic_quantile=0.999))["failed"]


@pytest.mark.parametrize(("n", "k", "expected"), [(30, 0, ""), (10, 0, "U"), (30, 10, "C"), (30, 1, "U")])
def test_recontact_is_a_probability_with_a_clopper_pearson_bound(n, k, expected):
    """Regression (defect 3): no re-contact in a few seeds was taken as proof.  0 of 10 is undecided
    (upper 0.206), 0 of 30 passes (0.074), 10 of 30 fails (lower bound 0.224 > 0.1)."""
    cell = verdict(rows(n=n, recontacted=lambda s: s < k, recontacts=lambda s: int(s < k)))
    assert cell["limiting"] == expected and cell["n_recontact"] == k and cell["p_recontact"] == k / n
    assert cell["p_recontact_upper"] == pytest.approx(
        binomtest(k, n, alternative="less").proportion_ci(0.9, method="exact").high, rel=1e-9)
    assert cell["p_recontact_lower"] == pytest.approx(
        binomtest(k, n, alternative="greater").proportion_ci(0.9, method="exact").low, rel=1e-9, abs=1e-12)


def test_a_count_column_stands_in_for_the_flag():
    cell = verdict(rows(recontacted=None, recontacts=lambda s: 2 if s < 10 else 0))
    assert cell["failed"] == "C" and cell["n_recontact"] == 10


def test_low_tension_fails_s_without_any_slack():
    """Regression (defect 4): a snatch after a near-slack rope passed (slack counted only at 0 N).  A
    lowest tension of 5 % of the static hook load against a 10 % margin is an S event."""
    cell = verdict(rows(min_tension_fraction=0.05))
    assert cell["failed"] == "S" and cell["p_low_tension"] == 1.0 and cell["p_slack"] == 0.0
    assert verdict(rows(min_tension_fraction=0.05), Criteria(1.3, 6, 3, min_tension_fraction=0.04))["operable"]
    slack = verdict(rows(slacked=None, slack_events=lambda s: int(s % 2 == 0)))
    assert slack["failed"] == "S" and slack["n_slack"] == 15


def test_the_hook_speed_rule():
    assert verdict(rows(v_hook_required_en13852=lambda s: 0.6 if s == 7 else 0.3))["failed"] == "H"
    cell = verdict(rows())
    assert cell["operable"] and cell["v_hook_required"] == 0.3
    assert verdict(rows(v_hook_required_dnv=0.51), Criteria(1.3, 6, 3, hook_speed_rule="dnv"))["failed"] == "H"
    missing = verdict(rows(v_hook_required_api2c=lambda s: None if s == 0 else 0.1),
                      Criteria(1.3, 6, 3, hook_speed_rule="api2c"))
    assert missing["limiting"] == "U" and missing["undecided"] == "H"  # a missing value is not a pass
    assert missing["v_hook_required"] == 0.1
    both = verdict(rows(v_hook_required_en13852=lambda s: None if s == 0 else 0.7))
    assert both["failed"] == "H" and both["undecided"] == ""  # a known 0.7 > 0.5 decides, the gap does not matter
    none = verdict(rows(v_hook_required_en13852=9.0), Criteria(1.3, 6, 3, hook_speed_rule="none"))
    assert none["operable"] and math.isnan(none["v_hook_required"])


def test_the_letters_order_and_the_undecided_verdict():
    data = (rows(1, 6) + rows(2, 6, error=lambda s: "diverged" if s == 0 else None)
            + rows(3, 6, lift_off_time=lambda s: math.nan if s == 1 else 5.0)
            + rows(4, 6, max_offlead_deg=20.0, min_tension_fraction=0.0, slacked=True)
            + rows(5, 6, n=8, max_sidelead_deg=20.0))
    got = {c["hs"]: (c["operable"], c["limiting"], c["failed"], c["undecided"], c["decided"])
           for c in operability(data, CRITERIA)}
    assert got == {1: (True, "", "", "", True), 2: (False, "F", "F", "", True), 3: (False, "N", "N", "", True),
                   4: (False, "S", "SO", "", True),
                   5: (False, "L", "L", "CSO", True)}  # 8 lifts: C, S and O cannot pass, L fails 8 of 8
    undecided = verdict(rows(n=8))
    assert undecided["limiting"] == "U" and not undecided["operable"] and not undecided["decided"]


def test_the_method_text_states_the_method():
    for phrase in ("maximum likelihood", "parametric bootstrap", "Clopper-Pearson", "10000", "F, N, E, C, S, H, O, L"):
        assert phrase in METHOD
    assert "confidence 0.9" in method(CRITERIA) and "hook_speed_rule en13852" in method(CRITERIA)
    assert op.LETTERS["U"] and set(op.ORDER) | {"U"} == set(op.LETTERS)
