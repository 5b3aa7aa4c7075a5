"""``report.md``: the tables, the figures and a comparison with the paper's text.

Every number in the report is computed from the runs; every comparison with
the paper states the paper's claim, our figures, and a verdict that follows
from those figures by the rule written next to it.
"""

from __future__ import annotations

import datetime as dt
import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..._version import __version__
from ...api.files import written_whole
from ...api.scenarios import SCENARIOS
from ...api.spec import CraneSpec
from ...kernels.kinematics import PAPER_EQ33
from .cases import (
    ALL_FLEXIBLE,
    CONVERGENCE_SERIES,
    ONE_FLEXIBLE,
    PAPER_STEP,
    SECTION3,
    SECTION4,
    SECTION4_CASES,
    TIMED_RUNS,
)
from .metrics import HOOK_SPEED_DELAY
from .tables import PAPER_TIMES

__all__ = ["write_report"]

CONVERGED = 0.01  # a convergence point is "within 1 %" of the finest discretization


# --------------------------------------------------------------------------- formatting


def _luffing_rope(rope) -> str:
    """The luffing rope as the assumptions list states it: its path and its stiffness law."""
    law = (f"{_g(rope.stiffness)} N/m (constant, as the paper)" if rope.stiffness_law == "constant"
           else f"E F / L with E F = {_g(rope.youngs_modulus * rope.area)} N (like eq. 27)")
    falls = "1 fall" if rope.falls == 1 else f"{rope.falls} falls"
    return f"from its drum on the king frame over the frame apex to the boom head ({falls}), stiffness {law}"

def _f(value: float, digits: int = 3) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "-"
    return f"{value:.{digits}f}"


def _g(value: float, digits: int = 3) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "-"
    return f"{value:.{digits}g}"


def _pct(value: float, digits: int = 2) -> str:
    return "-" if math.isnan(value) else f"{100 * value:+.{digits}f} %"


def _mmss(seconds: float) -> str:
    return f"{int(seconds // 60)}:{int(round(seconds % 60)):02d}"


def _table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return "\n".join(lines) + "\n"


def _verdict(ok: bool) -> str:
    return "**agrees**" if ok else "**does not agree**"


# --------------------------------------------------------------------------- comparisons


def _max_deviation(histories: Mapping[str, Mapping[str, np.ndarray]], column: str, reference: str,
                   cases: Sequence[str]) -> float:
    """Largest |case - reference| over time and over ``cases`` (all on the same time grid)."""
    ref = np.asarray(histories[reference][column])
    worst = 0.0
    for case in cases:
        values = np.asarray(histories[case][column])
        n = min(len(values), len(ref))
        worst = max(worst, float(np.max(np.abs(values[:n] - ref[:n]))))
    return worst


def _flexibility_claim(histories, reference: str, cases: Sequence[str]) -> dict[str, float]:
    """How much the flexible ``cases`` move z, z'' and eta away from the rigid ``reference``."""
    ref = histories[reference]
    lift = float(np.max(ref["load_z"]) - np.min(ref["load_z"]))
    peak_az = float(np.max(np.abs(ref["load_az"])))
    dz = _max_deviation(histories, "load_z", reference, cases)
    daz = _max_deviation(histories, "load_az", reference, cases)
    deta = _max_deviation(histories, "dynamic_coefficient", reference, cases)
    return dict(lift=lift, dz=dz, dz_rel=dz / lift, peak_az=peak_az, daz=daz, daz_rel=daz / peak_az, deta=deta)


def _flexibility_text(c: Mapping[str, float], label: str, claims: list, what: str) -> list[str]:
    # rule: z changes by less than 5 % of the lift and z'' by at least 3x that, relative to its peak
    ok = c["dz_rel"] < 0.05 and c["daz_rel"] >= 3 * c["dz_rel"]
    claims.append((f"{what}: flexibility hardly changes z, but changes z'' and eta", ok))
    return [
        f"Against the rigid crane, {label} move the load's z by at most {_f(c['dz'], 3)} m "
        f"({_f(100 * c['dz_rel'], 2)} % of the {_f(c['lift'], 1)} m lift), its z'' by up to "
        f"{_f(c['daz'], 2)} m/s² ({_f(100 * c['daz_rel'], 0)} % of the rigid crane's peak "
        f"{_f(c['peak_az'], 2)} m/s²) and eta by up to {_f(c['deta'], 3)}.",
        f"The paper: flexibility has a slight influence on z and a larger one on z'' and eta. "
        f"Ours {_verdict(ok)} (rule: z moves by less than 5 % of the lift, z'' by at least three "
        f"times that share of its peak).",
    ]


# --------------------------------------------------------------------------- sections


def _header(result, parts, max_sdes, machine) -> list[str]:
    return [
        "# The paper reproduced: MRFEM model of an offshore pedestal crane",
        "",
        "Sections 3 and 4 of *Application of the rigid finite element method for modelling an offshore "
        "pedestal crane* redone with offshore-crane-sim. Written by `crane-sim paper` "
        f"(offshore-crane-sim {__version__}) on {dt.date.today().isoformat()}: parts "
        f"{', '.join(parts)}; convergence study up to {max_sdes} sdes; {len(result.results)} runs on "
        f"{result.workers} worker process(es) in {_f(result.wall, 1)} s of wall time; machine: "
        f"{machine['cores']} core(s), {machine['processor']}, Python {machine['python']}.",
        "",
        "Every number below is computed from the runs. Every table is also a CSV file next to this "
        "report; the run writes the histories behind the figures into `data/` (one CSV per case, "
        "about 20 MB).",
        "",
    ]


def _assumptions(spec: CraneSpec) -> list[str]:
    p, f, b, h, hr = spec.pedestal, spec.frame, spec.boom, spec.hoist, spec.hoist_rope
    s3 = SCENARIOS[SECTION3].params
    s4 = SCENARIOS[SECTION4].params
    demand = dict(SCENARIOS[SECTION3].schedule)[0.0]["hoist_speed_cmd"]  # m/s at the hook
    wn = hr.reeving * demand / h.drum_radius
    heave0 = float(np.sum(PAPER_EQ33[:, 1] * np.sin(PAPER_EQ33[:, 3])))  # eq. (33) at t = 0
    # the motor speed at which its torque carries the load statically (M = m_L g r / n)
    load_share = s3["load_mass"] / (h.torque_margin * h.rated_load)
    settled = demand * (h.no_load_speed_ratio - (h.no_load_speed_ratio - 1.0) * load_share)
    return [
        "## What we assumed where the paper is silent",
        "",
        "- **Crane data.** The paper gives the pedestal height (31.9 m), the frame (\"nearly 15 m\"), the "
        "boom (\"about 59 m\") and the load (10 t); the rest comes from `docs/reference-crane.md`, "
        "shipped as the built-in spec (`crane_model/data/reference_crane.toml`). Here: pedestal "
        f"{_g(p.height)} m x {_g(p.outer_diameter)} m, wall {_g(p.wall_thickness)} m, steel; king frame "
        f"{_g(spec.king_frame.mass / 1e3)} t, rigid; frame {_g(f.height)} m, EI {_g(f.bending_stiffness)} N m²; "
        f"boom {_g(b.length)} m, EI {_g(b.bending_stiffness_luffing)} / {_g(b.bending_stiffness_slewing)} N m², "
        f"{_g(b.mass_per_length)} kg/m; hoist rope E F = {_g(hr.youngs_modulus * hr.area)} N, drum radius "
        f"{_g(h.drum_radius)} m; luffing rope {_luffing_rope(spec.luffing_rope)}; sde damping "
        f"b = {_g(spec.sde.damping_time)} s x c, rope damping b = {_g(hr.damping_time)} s x c.",
        f"- **\"Gear 2\"** is read as a reeving of {hr.reeving}: {hr.reeving} falls between boom head and hook, "
        "so the hook moves at half the rope speed and carries twice the rope tension. `hoist_rope_force` and "
        "eta (eq. 34) are the force on the hook, of all falls.",
        f"- **Motor characteristic (Fig. 5, not printed numerically).** The torque on the drum falls linearly "
        f"with drum speed, M(w) = M_n (w_0 - w)/(w_0 - w_n), clipped to 0..{_g(h.max_torque_ratio)} M_n, with "
        f"w_n = {_f(wn, 3)} rad/s ({_g(demand)} m/s at the hook), w_0 = {_g(h.no_load_speed_ratio)} w_n and "
        f"M_n = {_g(h.torque_margin)} x (m_L g / {hr.reeving}) r. A 10 t load therefore settles at "
        f"{_f(settled, 4)} m/s; a holding brake keeps the drum still until the start.",
        "- **Hoist rope stiffness** follows eq. (27) with the whole rope length from drum to hook, falls "
        "included.",
        f"- **Section 3 start.** The load rests on a deck {_g(-spec.deck.height)} m below the crane base's rest "
        f"position, under the boom head, with {_g(s3['rope_slack'])} m of extra rope; boom at "
        f"{_g(math.degrees(s3['initial_boom_angle']))} deg. The deck is an elastic unilateral contact "
        f"({_g(spec.deck.stiffness)} N/m, {_g(spec.deck.damping)} N s/m) with Coulomb friction mu = "
        f"{_g(spec.deck.friction_coefficient)}. Eq. (33) puts the base at "
        f"{heave0:+.2f} m at t = 0; the crane starts in the static state on the moving base (quasi-static "
        f"start). Hook demand {_g(demand)} m/s from t = 0.",
        "- **Lift-off** is the first instant the deck contact force is zero; rope taut the first instant "
        "the hoist rope force is above zero. z'' is the load's vertical acceleration from the equations "
        "of motion (not a finite difference).",
        f"- **Section 4.** Eq. (38) is printed garbled (\"1,5 sin(2 pi z/8) t\"); we read it as "
        f"z_A = 1.5 sin(2 pi t / 8) m. The paper does not say how long the rope is or what the hoist does: the "
        f"load hangs {_g(s4['hanging_rope_length'])} m below the boom head on the braked drum. The pedestal is "
        f"the section-3 one ({_g(p.height)} m; section 4.2 prints 39.1 m, but Table 1 is only consistent with "
        f"31.9 m), the flange radius {_g(p.flange_radius, 4)} m. `zast` takes M and l(1,0) from Table 1 as "
        "smooth (C4) functions of the pedestal-top bending angle through every row, at every RK4 stage, with "
        "l(1,0)'s dependence on the angle in the kinematics and the potential the integral of M dphi (a "
        "Lagrangian system; below row 1 the stiffness tends to the tube's EI/H).",
        f"- **Integration.** RK4 with a fixed step of {_g(PAPER_STEP * 1e3)} ms, or 0.8 of the stability limit "
        "of the linearised model where that is smaller (the step column of the tables). The paper does not "
        "give its step or its simulated duration; ours is "
        f"{_g(SCENARIOS[SECTION3].t_end)} s for both sections, recorded every 0.01 s.",
        "- **Natural frequencies** (convergence study) are the undamped ones of the linearised equations at "
        "the static state with the load hanging 1 m above the deck (the state just after lift-off), base at "
        "rest, drives held. The load's two pendulum modes are left out (identified by their kinetic energy, "
        "more than half horizontal load motion); their frequency, sqrt(g/l)/(2 pi), does not depend on the "
        "discretization.",
        "",
    ]


def _section3(result, tables, claims: list) -> list[str]:
    hist = {r.job.discretization: r.history for r in result.results
            if r.job.scenario == SECTION3 and r.history is not None}
    rows = tables["section3"]
    out = ["## Section 3: lifting the load off a motionless supply vessel", ""]
    out += [
        "### Figs. 7 and 8: every component flexible", "",
        "![Fig. 7 analogue](fig07_load_z_and_acceleration.png)", "",
        "![Fig. 8 analogue](fig08_dynamic_coefficient.png)", "",
        "![Figs. 7-8 around the lift-off](fig08_dynamic_coefficient_lift_off.png)", "",
    ]
    flexible = [c for c in ALL_FLEXIBLE if c != "K0W0J0"]
    out += _flexibility_text(_flexibility_claim(hist, "K0W0J0", flexible), "K1W1J1, K3W3J3 and K5W5J5", claims,
                             "Figs. 7-8 (all components flexible)")
    by = {r["case"]: r for r in rows}
    flex, rigid = by["K3W3J3"], by["K0W0J0"]
    later = "later" if flex["lift_off_time"] > rigid["lift_off_time"] else "earlier"
    less = "less" if flex["peak_eta"] < rigid["peak_eta"] else "more"
    out += [
        "",
        f"K3W3J3 lifts off {later} than the rigid crane ({_f(flex['lift_off_time'], 2)} s against "
        f"{_f(rigid['lift_off_time'], 2)} s: the structure deflects while the rope force builds up) and snatches "
        f"{less} (peak eta {_f(flex['peak_eta'], 3)} against {_f(rigid['peak_eta'], 3)}). After the snatch the "
        "loads oscillate at different frequencies (the convergence study's f1), so the z'' curves drift out "
        "of phase, which is where they differ most. K3W3J3 and K5W5J5 differ in peak eta by "
        f"{_g(abs(flex['peak_eta'] - by['K5W5J5']['peak_eta']), 2)}.",
        "",
    ]
    out += ["### Fig. 9 and its companions: one component flexible at a time", ""]
    for component, cases in ONE_FLEXIBLE.items():
        out += [f"![only the {component} flexible](fig09_{component}_flexible.png)", ""]
        claim = _flexibility_claim(hist, "K0W0J0", cases[1:])
        etas = ", ".join(f"{c} {_f(by[c]['peak_eta'], 3)}" for c in cases)
        out += [f"**Only the {component} flexible.** " + " ".join(_flexibility_text(claim, ", ".join(cases[1:]), claims,
                                                                        f"Fig. 9 ({component} only)")),
                f"Peak eta: {etas}.", ""]
    out += [
        "The paper shows only the flexible pedestal (its Fig. 9) and refers to [19] for the frame and the "
        "boom, so for those two there is no printed result to compare with.",
        "",
        "### The cases in numbers", "",
        f"Hook speed: the least-squares slope of the hook's height below the boom head from "
        f"{_g(HOOK_SPEED_DELAY)} s after lift-off to the end (the base heave drops out). Late eta: its range over "
        "the last 10 s, where the base heave of eq. (33) alone makes it swing.",
        "",
    ]
    header = ["case", "coords", "step [ms]", "rope taut [s]", "lift-off [s]", "peak eta", "at [s]",
              "peak abs z'' [m/s²]", "peak luffing rope force [kN]", "max pedestal top tilt [mrad]",
              "hook speed [m/s]", "late eta"]
    body = [[r["case"], str(r["coordinates"]), _f(r["step"] * 1e3, 3), _f(r["rope_taut_time"], 2),
             _f(r["lift_off_time"], 2), _f(r["peak_eta"], 3), _f(r["peak_eta_time"], 2), _f(r["peak_abs_az"], 2),
             _f(r["peak_luff_rope_force"] / 1e3, 1), _f(r["max_pedestal_top_tilt"] * 1e3, 3), _f(r["hook_speed"], 4),
             f"{_f(r['late_eta_min'], 3)} .. {_f(r['late_eta_max'], 3)}"] for r in rows]
    out += [_table(header, body), "File: `section3_cases.csv`.", ""]
    return out


def _table1(rows) -> list[str]:
    out = ["### Table 1: equivalent parameters from the FEM columns", "",
           "phi_k (eq. 35), l(1,0) (eq. 36) and c (eq. 37) recomputed from the printed M_k, dU_y and dU_z, "
           "next to the printed values. The printed stiffness column (labelled N/m) is read as kN m/rad; it "
           "was evidently computed from phi_k rounded to 0.01 deg, which is what the column \"c from rounded "
           "phi\" does. The run-time law of `zast` uses the exact c.", ""]
    header = ["No.", "M_k [kN m]", "phi_k [deg]", "printed", "l(1,0) [mm]", "printed", "diff",
              "c from rounded phi [10⁶ kN m/rad]", "printed", "diff", "exact c [10⁶ kN m/rad]"]
    body = [[str(r["no"]), _g(r["M_k"] / 1e3, 5), _f(r["phi_deg"], 4), _f(r["phi_deg_printed"], 2),
             _f(r["l10"] * 1e3, 0), _f(r["l10_printed"] * 1e3, 0), _pct(r["l10_rel"]),
             _f(r["c_as_printed"] / 1e9, 3), _f(r["c_printed"] / 1e9, 2), _pct(r["c_as_printed_rel"], 2),
             _f(r["c"] / 1e9, 3)] for r in rows]
    rounded_ok = all(round(r["phi_deg"], 2) == r["phi_deg_printed"] for r in rows)
    worst_l = max(abs(r["l10_rel"]) for r in rows[4:])
    worst_l_all = max(rows, key=lambda r: abs(r["l10_rel"]))
    worst_c = max(abs(r["c_as_printed_rel"]) for r in rows)
    out += [_table(header, body), "",
            f"phi_k rounded to 0.01 deg equals the printed column in {'every' if rounded_ok else 'not every'} row. "
            f"l(1,0) agrees within {_f(100 * worst_l, 3)} % in rows 5-20; the largest difference is in row "
            f"{worst_l_all['no']} ({_pct(worst_l_all['l10_rel'])}), where dU_z is printed with two significant "
            "figures and eq. (36) amplifies that rounding at small angles. c from the rounded angle agrees with "
            f"the printed column within {_f(100 * worst_c, 2)} % (the printed three figures). File: `table1.csv`.",
            ""]
    return out


def _section4(result, tables, claims: list) -> list[str]:
    by_key = {r.job.key: r for r in result.results}
    hist = {name: by_key[(SECTION4, d, pm)].history for name, (d, pm) in SECTION4_CASES.items()}
    out = ["## Section 4: the equivalent pedestal against the RFEM pedestal", ""]
    out += _table1(tables["table1"])
    out += ["### Fig. 13: load z and hoist rope force", "", "![Fig. 13 analogue](fig13_pedestal_models.png)", ""]
    ref = "cyl_3"
    dev = {name: {col: _max_deviation(hist, col, ref, [name]) for col in ("load_z", "hoist_rope_force")}
           for name in ("zast", "cyl_0", "cyl_1")}
    f_ref = np.asarray(hist[ref]["hoist_rope_force"])
    f_mean = float(np.mean(f_ref))
    f_amp = 0.5 * float(np.max(f_ref) - np.min(f_ref))
    offset = float(np.mean(np.asarray(hist["cyl_0"]["load_z"]) - np.asarray(hist[ref]["load_z"])))
    late = np.asarray(hist[ref]["time"]) > 8.0  # eq. (38): one heave period
    late_rigid_f = float(np.max(np.abs(np.asarray(hist["cyl_0"]["hoist_rope_force"])[late] - f_ref[late])))
    rigid_z = dev["cyl_0"]["load_z"] > 2 * max(dev["zast"]["load_z"], dev["cyl_1"]["load_z"])
    rigid_f = dev["cyl_0"]["hoist_rope_force"] > 2 * max(dev["zast"]["hoist_rope_force"],
                                                       dev["cyl_1"]["hoist_rope_force"])
    model_same = max(dev["zast"]["load_z"], dev["cyl_1"]["load_z"]) < 0.1 * (
        0.5 * float(np.max(hist[ref]["load_z"]) - np.min(hist[ref]["load_z"])))
    claims += [("Fig. 13: a rigid pedestal changes the load's z", rigid_z),
               ("Fig. 13: a rigid pedestal changes the rope force most markedly", rigid_f),
               ("Fig. 13: the pedestal model (zast, cyl_1, cyl_3) makes almost no difference", model_same)]
    rows = [[name, _f(dev[name]["load_z"], 4), _f(dev[name]["hoist_rope_force"] / 1e3, 2),
             _f(100 * dev[name]["hoist_rope_force"] / f_amp, 1)] for name in ("cyl_0", "cyl_1", "zast")]
    out += [
        f"Largest deviation from `cyl_3` (the finest pedestal) over the run; the rope force of `cyl_3` swings "
        f"by ±{_f(f_amp / 1e3, 1)} kN about {_f(f_mean / 1e3, 1)} kN.",
        "",
        _table(["case", "load z [m]", "hoist rope force [kN]", "force, % of the swing"], rows),
        f"- The paper: a rigid pedestal gives results somewhat different from a flexible one. Ours "
        f"{_verdict(rigid_z)} for z: the rigid pedestal's load hangs {_f(offset, 3)} m higher on average (the "
        "flexible pedestal tilts under the load moment), while the three flexible models stay within "
        f"{_f(max(dev['zast']['load_z'], dev['cyl_1']['load_z']), 3)} m of each other (rule: the rigid "
        "pedestal's deviation is more than twice the others').",
        f"- The paper: the differences are particularly marked in the rope force. Ours {_verdict(rigid_f)}: "
        f"the rigid pedestal's force departs by up to {_f(dev['cyl_0']['hoist_rope_force'] / 1e3, 2)} kN, "
        f"`zast` by {_f(dev['zast']['hoist_rope_force'] / 1e3, 2)} kN and `cyl_1` by "
        f"{_f(dev['cyl_1']['hoist_rope_force'] / 1e3, 2)} kN (same rule); after the first heave period "
        f"(8 s) the rigid pedestal's force stays within {_f(late_rigid_f / 1e3, 2)} kN of `cyl_3`. "
        + ("" if rigid_f else "The heave is slow next to the lowest natural frequency of the crane with the "
           "load hanging, so in every model the rope force follows the base acceleration nearly statically; "
           "the pedestal's flexibility shows in small ripples only."),
        f"- The paper: the method of modelling the flexibility and the number of elements make almost no "
        f"difference. Ours {_verdict(model_same)} (rule: `zast` and `cyl_1` stay within 10 % of the z amplitude "
        "of `cyl_3`).",
        "",
    ]
    out += _timing(tables["timing"], claims)
    return out


def _timing(rows, claims: list) -> list[str]:
    header = ["case", "model", "coords", "step [ms]", "simulated [s]", "our wall [s]", "real-time factor",
              "paper [mm:ss]", "ours / cyl_0", "paper / cyl_0"]
    body = [[r["case"], f"{r['discretization']} {r['pedestal_model']}", str(r["coordinates"]),
             _f(r["step"] * 1e3, 3), _g(r["simulated"]), _f(r["wall"], 3), _f(r["real_time_factor"], 0),
             _mmss(r["paper_wall"]), _f(r["relative_to_cyl_0"], 2), _f(r["paper_relative_to_cyl_0"], 2)]
            for r in rows]
    by = {r["case"]: r for r in rows}
    ours = by["zast"]["wall"] / by["cyl_1"]["wall"]
    paper = PAPER_TIMES["zast"] / PAPER_TIMES["cyl_1"]
    claims.append(("Timing: zast costs about as much as cyl_1", abs(ours - 1) < 0.25))
    return [
        "### Computation times", "",
        f"Our wall time per case: the median of {TIMED_RUNS} timed runs after one untimed run (numba "
        "compiled), each a whole run (static state, stability check, RK4, outputs), all four with the "
        "same simulated duration and step, run one at a time in one process after every other run "
        "(the cases interleaved round by round, so the machine's drift spreads over all four). The "
        "paper's times are from a Core 2 Duo P8600 @ 2.40 GHz, with its duration and step not stated, "
        "so only the ratios between the cases compare.",
        "",
        _table(header, body),
        f"The paper's point: `zast` and `cyl_1` (both one sde) cost nearly the same ({_f(paper, 2)}x), so the "
        f"equivalent pedestal buys no speed. Ours: `zast` costs {_f(ours, 2)}x `cyl_1`, which "
        f"{_verdict(abs(ours - 1) < 0.25)} (rule: within 25 %). It solves the same number of coordinates; what it "
        "adds per RK4 stage is the law (a Newton inversion of phi(M)) and the terms of l(1,0)'s motion and of its "
        "elements' varying masses. File: `timing.csv`.",
        "",
    ]


def _first_converged(rows, key: str) -> int | None:
    final = rows[-1][key]
    for i, row in enumerate(rows):
        if all(abs(r[key] / final - 1) <= CONVERGED for r in rows[i:]):
            return row["n"]
    return None


def _convergence(table: Mapping[str, Sequence[Mapping[str, Any]]], max_sdes: int) -> list[str]:
    out = ["## Convergence with the number of sdes", "",
           "The paper: \"it is always worthwhile to check what number of ses should be used\". Peak eta of the "
           "section-3 lift and the first two natural frequencies (sway aside) against the number of sdes, in "
           "one component at a time and in all three at once.", "",
           "![convergence](convergence.png)", ""]
    names = {"pedestal": "pedestal (KnW0J0)", "frame": "frame (K0WnJ0)", "boom": "boom (K0W0Jn)",
             "all": "all three (KnWnJn)"}
    summary = []
    for series in CONVERGENCE_SERIES:
        rows = table[series]
        n_eta, n_f1, n_f2 = (_first_converged(rows, k) for k in ("peak_eta", "f1", "f2"))
        need = max(n for n in (n_eta, n_f1, n_f2) if n is not None)
        at = rows[need]
        summary.append([names[series], str(n_eta), str(n_f1), str(n_f2), at["case"], str(at["coordinates"]),
                        _f(at["wall"], 2), _f(rows[-1]["wall"], 2)])
    out += [f"From which n every finer point stays within {_g(100 * CONVERGED)} % of n = {max_sdes}:", "",
            _table(["sdes in", "peak eta", "f1", "f2", "enough", "coords", "its wall [s]",
                    f"wall at n = {max_sdes} [s]"], summary), ""]
    for series in CONVERGENCE_SERIES:
        rows = table[series]
        out += [f"**{names[series]}**", "",
                _table(["n", "case", "coords", "step [ms]", "stable step [ms]", "wall [s]", "peak eta",
                        "peak abs z'' [m/s²]", "f1 [Hz]", "f2 [Hz]"],
                       [[str(r["n"]), r["case"], str(r["coordinates"]), _f(r["step"] * 1e3, 3),
                         _f(r["stable_step"] * 1e3, 3), _f(r["wall"], 2), _f(r["peak_eta"], 4),
                         _f(r["peak_abs_az"], 3), _f(r["f1"], 4), _f(r["f2"], 4)] for r in rows]), ""]
    sway = table["all"][0]["sway_frequency"]
    out += [f"The load's pendulum modes, left out above, are at {_f(sway, 4)} Hz in every case. "
            "The paper's conclusion, that two rigid elements (one sde) are enough for the pedestal, holds for "
            "its motion of the load; the table says how many a frequency or a peak needs. File: "
            "`convergence.csv`.", ""]
    return out


def write_report(result, spec: CraneSpec, parts: Sequence[str], max_sdes: int, machine: Mapping[str, Any],
                 failures: Sequence[Any], path: str | os.PathLike) -> Path:
    """Write ``report.md`` for ``result`` (a :class:`crane_model.apps.paper.PaperResult`)."""
    lines = _header(result, parts, max_sdes, machine)
    if failures:
        lines += ["## Runs that stopped", ""]
        lines += [f"- {f.job.scenario} {f.job.discretization} {f.job.pedestal_model}: {f.error}" for f in failures]
        lines += [""]
    claims: list[tuple[str, bool]] = []
    body = _assumptions(spec)
    if "section3" in parts:
        body += _section3(result, result.tables, claims)
    if "section4" in parts:
        body += _section4(result, result.tables, claims)
    if "convergence" in parts:
        body += _convergence(result.tables["convergence"], max_sdes)
    if claims:
        lines += ["## The paper's observations against ours", "",
                  _table(["the paper observes", "ours"],
                         [[claim, "agrees" if ok else "does not agree"] for claim, ok in claims]),
                  "Each verdict follows from the figures by the rule stated where it is discussed below.", ""]
    lines += body
    path = Path(path)
    with written_whole(path) as partial:
        partial.write_text("\n".join(lines))
    return path
