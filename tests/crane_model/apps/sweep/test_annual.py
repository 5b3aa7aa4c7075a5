"""The answer for a year (issue 22, item 11): scatter-diagram percentages and weather windows against
numbers computed by hand on small synthetic tables, the alpha table against its transcription, the
file checks, and ``crane-sim operability`` end to end."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from crane_model.apps.cli import main
from crane_model.apps.sweep import annual as A
from crane_model.errors import InputError

# A 2 x 3 grid (Hs 1, 2; Tp 6, 8, 10) at heading 180, load 10 t, hook 0.5 m/s:
#            Tp 6   Tp 8   Tp 10
#   Hs 2.0   ok     E      ok
#   Hs 1.0   ok     ok     U
OPERABILITY = """\
hs,tp,heading_deg,load_mass,hook_speed,seeds,eta_mean,operable,limiting,failed,undecided
1.0,6.0,180.0,10000.0,0.5,10,1.1,True,,,
1.0,8.0,180.0,10000.0,0.5,10,1.1,True,,,
1.0,10.0,180.0,10000.0,0.5,40,1.1,False,U,,C
2.0,6.0,180.0,10000.0,0.5,10,1.2,True,,,
2.0,8.0,180.0,10000.0,0.5,10,1.9,False,E,E,
2.0,10.0,180.0,10000.0,0.5,10,1.2,True,,,
"""


def write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


@pytest.fixture
def sweep_dir(tmp_path: Path) -> Path:
    write(tmp_path / "operability.csv", OPERABILITY)
    return tmp_path


def test_scatter_percentage_equals_the_hand_count(sweep_dir: Path, tmp_path: Path):
    """Each bin by the rule, by hand:
    (0.5, 6)  Hs->1, Tp 6 only: ok                         -> operable, 0.10
    (0.5, 7)  Hs->1, Tp 6 and 8: ok ok                      -> operable, 0.20
    (1.5, 7)  Hs->2, Tp 6, 8 at Hs 1, 2: (2, 8) is E        -> no,       0.25
    (1.5, 6)  Hs->2, Tp 6 at Hs 1, 2: ok ok                 -> operable, 0.15
    (0.5, 9)  Hs->1, Tp 8 and 10: (1, 10) is U              -> no,       0.05
    (2.0, 10) Hs 2 on the grid, Tp 10: (1, 10) U below it   -> no,       0.05
    (2.5, 6)  above the largest grid Hs                     -> no,       0.10
    (0.5, 5)  below the smallest grid Tp                    -> no,       0.10
    operable 0.10 + 0.20 + 0.15 = 45 %; outside the grid 0.10 + 0.10 = 20 %."""
    scatter = write(tmp_path / "s.csv", "hs,tp,probability\n0.5,6,0.10\n0.5,7,0.20\n1.5,7,0.25\n1.5,6,0.15\n"
                                        "0.5,9,0.05\n2.0,10,0.05\n2.5,6,0.10\n0.5,5,0.10\n")
    rows = A.annual_operability(A.panels(A.load_cells(sweep_dir / "operability.csv")), A.load_scatter(scatter))
    assert len(rows) == 1
    # sums of a few decimal fractions: equal to the hand value within float round-off
    assert rows[0]["percent_operable"] == pytest.approx(45.0, abs=1e-9)
    assert rows[0]["percent_outside_grid"] == pytest.approx(20.0, abs=1e-9)
    assert (rows[0]["heading_deg"], rows[0]["load_mass"], rows[0]["hook_speed"]) == (180.0, 10000.0, 0.5)


def test_counts_are_normalised_and_a_missing_cell_is_not_operable(tmp_path: Path):
    """The same verdicts with cell (2, 10) left out of the sweep and counts instead of probabilities:
    bin (1.5, 9) needs (1, 8) (1, 10) (2, 8) (2, 10): missing -> no; (0.5, 8) -> ok. 3 of 4 counts."""
    text = "\n".join(line for line in OPERABILITY.splitlines() if not line.startswith("2.0,10.0")) + "\n"
    text = text.replace("1.0,10.0,180.0,10000.0,0.5,40,1.1,False,U,,C", "1.0,10.0,180.0,10000.0,0.5,10,1.1,True,,,")
    write(tmp_path / "operability.csv", text)
    scatter = write(tmp_path / "s.csv", "hs,tp,count\n1.5,9,1\n0.5,8,3\n")
    rows = A.annual_operability(A.panels(A.load_cells(tmp_path / "operability.csv")), A.load_scatter(scatter))
    assert rows[0]["percent_operable"] == pytest.approx(75.0, abs=1e-12)


def test_operational_limit_per_tp(sweep_dir: Path):
    """OP_LIM(tp): Tp 6 -> 2 m; Tp 7 (6 and 8) -> 1 m; Tp 8 -> 1 m; Tp 9 (8 and U at 10) -> none;
    outside the grid -> none."""
    (panel,) = A.panels(A.load_cells(sweep_dir / "operability.csv"))
    got = [panel.hs_limit(t) for t in (6.0, 7.0, 8.0, 9.0, 10.0, 5.0, 11.0)]
    assert got[:3] == [2.0, 1.0, 1.0]
    assert all(math.isnan(x) for x in got[3:])


def test_alpha_table_is_the_transcription_and_interpolates_in_hs():
    """DNV-ST-N001 Table 2-4 as transcribed: T_POP <= 12 h row 0.68 0.80 0.83 0.84; a 30 h operation
    takes the 36 h row; OP_LIM 3 m is halfway between the 2 and 4 m columns; >= 6 m the last column;
    below 1 m no value."""
    assert A.alpha_factor(12.0, 1.0) == 0.68
    assert A.alpha_factor(10.0, 2.0) == 0.80
    assert A.alpha_factor(30.0, 3.0) == pytest.approx((0.75 + 0.77) / 2, abs=1e-12)
    assert A.alpha_factor(72.0, 9.0) == 0.76
    assert math.isnan(A.alpha_factor(24.0, 0.8))
    with pytest.raises(InputError, match="T_POP"):
        A.alpha_factor(80.0, 2.0)


def series(path: Path, hs: list[float], tp: float = 6.0, step_h: float = 3.0, start: str = "2024-01-31T12:00Z",
           gaps: dict[int, float] | None = None) -> Path:
    """A CSV series starting at ``start`` (ISO) with ``step_h`` steps; ``gaps`` adds hours before row i."""
    from datetime import datetime, timedelta

    t0 = datetime.fromisoformat(start)
    lines, t = ["time,hs,tp"], t0
    for i, h in enumerate(hs):
        if i:
            t += timedelta(hours=step_h + (gaps or {}).get(i, 0.0))
        lines.append(f"{t.isoformat().replace('+00:00', 'Z')},{h},{tp}")
    return write(path, "\n".join(lines) + "\n")


def test_weather_windows_equal_the_hand_count(sweep_dir: Path, tmp_path: Path):
    """Tp 6 -> OP_LIM 2 m; T_POP 6 h, T_C 6 h -> T_R 12 h, alpha (12 h row, 2 m) 0.80 -> OP_WF 1.6 m.
    3-hourly from 31 Jan 12:00 (samples 0-3 in January, 4-9 in February, from 1 Feb 00:00):
      hs   1.0 1.0 1.0 1.0 | 1.0 2.0 1.0 1.0 1.0 1.0
      good  y   y   y   y  |  y   n   y   y   y   y
    A window from k needs samples k..k+4 good (12 h = 4 steps) and k+4 <= 9:
      opens: k=0 yes; k=1..5 no (sample 5); k=6..9 cannot be decided (past the end).
    January: 4 starts, 1 window -> p = 0.25; waits: 0, then k=1..3 never open -> censored -> inf.
    February: 6 starts, 0 windows, all censored -> inf.
    Lower bounds: the first undecided start is k=6 (t = 18 h): January (0 + 15 + 12 + 9)/4 = 9 h;
    February (k=4: 6, k=5: 3, k=6..9: 0)/6 = 1.5 h."""
    path = series(tmp_path / "m.csv", [1.0] * 5 + [2.0] + [1.0] * 4)
    panel_list = A.panels(A.load_cells(sweep_dir / "operability.csv"))
    met = A.load_metocean(path)
    op_lim = A.operational_limits(A.select_panels(panel_list), met)
    assert op_lim.tolist() == [2.0] * 10
    res = A.weather_windows(met, op_lim, 6.0, 6.0)
    jan, feb = res.rows[0], res.rows[1]
    assert (jan["starts"], jan["windows"], jan["censored"]) == (4, 1, 3)
    assert jan["p_window"] == 0.25
    assert jan["mean_wait_h"] == math.inf
    assert jan["mean_wait_h_lower"] == pytest.approx(9.0, abs=1e-9)
    assert (feb["starts"], feb["windows"], feb["censored"]) == (6, 0, 6)
    assert feb["p_window"] == 0.0 and feb["mean_wait_h_lower"] == pytest.approx(1.5, abs=1e-9)
    assert all(r["starts"] == 0 and r["p_window"] is None for r in res.rows[2:])
    assert np.allclose(res.alpha, 0.80)


def test_uncensored_waits_and_a_gap_that_breaks_a_window(sweep_dir: Path, tmp_path: Path):
    """--alpha 1 (OP_WF = 2 m), T_R = 6 h (2 steps of 3 h). From 31 Jan 00:00, hs 1 3 1 1 1 1 1 1 with a
    7 h gap (a 10 h step) before sample 5: t = 0 3 6 9 12 22 | 25 28 h (samples 6, 7 in February).
    Good: y n y y y y y y. Intervals: 0-1 n, 1-2 n, 2-3 y, 3-4 y, 4-5 gap n, 5-6 y, 6-7 y.
    Opens (all intervals in [t, t + 6 h] workable, t + 6 h within the series): k=0 n, 1 n, 2 y,
    3 n (4-5), 4 n, 5 y (5-6, 6-7); k=6, 7 cannot be decided.
    January waits k=0..5: 6, 3, 0, 13, 10, 0 -> mean 32/6 h, none censored, p = 2/6.
    February: k=6, 7 censored -> inf; lower bound: time to the first undecided start (k=6): 0, 0."""
    path = series(tmp_path / "m.csv", [1, 3, 1, 1, 1, 1, 1, 1], start="2024-01-31T00:00Z", gaps={5: 7.0})
    panel_list = A.panels(A.load_cells(sweep_dir / "operability.csv"))
    met = A.load_metocean(path)
    res = A.weather_windows(met, A.operational_limits(panel_list, met), 3.0, 3.0, alpha=1.0)
    jan, feb = res.rows[0], res.rows[1]
    assert res.max_gap_h == pytest.approx(4.5)  # 1.5 x the median step of 3 h
    assert (jan["starts"], jan["windows"], jan["censored"]) == (6, 2, 0)
    assert jan["p_window"] == pytest.approx(2 / 6, abs=1e-15)
    assert jan["mean_wait_h"] == pytest.approx(32 / 6, abs=1e-9)
    assert jan["mean_wait_h_lower"] == jan["mean_wait_h"]
    assert (feb["starts"], feb["windows"], feb["censored"]) == (2, 0, 2)
    assert feb["mean_wait_h"] == math.inf and feb["mean_wait_h_lower"] == 0.0
    # with a longer allowed gap the 4-5 interval is workable: k=3 and k=4 open, waits 6 3 0 0 0 0
    res = A.weather_windows(met, A.operational_limits(panel_list, met), 3.0, 3.0, alpha=1.0, max_gap_h=12.0)
    assert res.rows[0]["windows"] == 4 and res.rows[0]["mean_wait_h"] == pytest.approx(9 / 6, abs=1e-9)


def test_heading_from_the_series_takes_the_worse_neighbour(tmp_path: Path):
    """Two swept headings, 90 (Tp 6 limit 2 m) and 180 (limit 1 m): a series heading of 135 takes
    min(2, 1) = 1 m; 90 exactly takes 2 m; without a series heading the most restrictive, 1 m."""
    rows = ["hs,tp,heading_deg,load_mass,hook_speed,operable,limiting"]
    for heading, ok2 in ((90.0, "True"), (180.0, "False")):
        rows += [f"1.0,6.0,{heading},1000.0,0.5,True,", f"2.0,6.0,{heading},1000.0,0.5,{ok2},"]
    write(tmp_path / "operability.csv", "\n".join(rows) + "\n")
    panel_list = A.panels(A.load_cells(tmp_path / "operability.csv"))
    write(tmp_path / "m.csv", "time,hs,tp,heading_deg\n0,1,6,135\n3,1,6,90\n6,1,6,180\n")
    met = A.load_metocean(tmp_path / "m.csv")
    assert A.operational_limits(panel_list, met).tolist() == [1.0, 2.0, 1.0]
    assert A.operational_limits(panel_list, met, use_series_heading=False).tolist() == [1.0, 1.0, 1.0]
    only_90 = A.select_panels(panel_list, heading_deg=90.0)
    assert [p.heading_deg for p in only_90] == [90.0]
    # --heading 90: the series' headings are not used; without it, one swept heading decides only its own
    assert A.operational_limits(only_90, met, use_series_heading=False).tolist() == [2.0, 2.0, 2.0]
    limits = A.operational_limits(only_90, met)
    assert math.isnan(limits[0]) and limits[1] == 2.0 and math.isnan(limits[2])
    with pytest.raises(InputError, match="--heading"):
        A.select_panels(panel_list, heading_deg=45.0)


@pytest.mark.parametrize("text, match", [
    ("hs,tp\n1,6\n", "exactly one.*neither"),
    ("tp,probability\n6,1\n", "missing column.*hs"),
    ("hs,tp,probability,count\n1,6,1,1\n", "exactly one"),
    ("hs,tp,probability,colour\n1,6,1,red\n", "unknown column.*colour"),
    ("hs,tp,probability\n1,6,-0.5\n2,6,1.5\n", "probability.*expected >= 0"),
    ("hs,tp,probability\n1,6,0.5\n2,6,0.4\n", "sum to 0.9"),
    ("hs,tp,probability\n1,6,nan\n", "not finite"),
    ("hs,tp,probability\n1,6,0.5\n1,6,0.5\n", "data rows 1 and 2"),
    ("hs,tp,probability\n1,0,1\n", "tp.*> 0"),
    ("hs,tp,count\n1,6,0\n", "positive total"),
    ("hs,tp,probability\n", "no data rows"),
])
def test_bad_scatter_files_are_refused_by_name(tmp_path: Path, text: str, match: str):
    with pytest.raises(InputError, match=match):
        A.load_scatter(write(tmp_path / "s.csv", text))


def test_bad_metocean_files_are_refused(tmp_path: Path):
    with pytest.raises(InputError, match="strictly"):
        A.load_metocean(write(tmp_path / "m.csv", "time,hs,tp\n3,1,6\n3,1,6\n"))
    with pytest.raises(InputError, match="ISO 8601"):
        A.load_metocean(write(tmp_path / "m.csv", "time,hs,tp\nyesterday,1,6\n"))
    with pytest.raises(InputError, match="unknown column.*wind"):
        A.load_metocean(write(tmp_path / "m.csv", "time,hs,tp,wind\n0,1,6,3\n"))
    with pytest.raises(InputError, match="not a regular file"):
        A.load_metocean(tmp_path)


# --------------------------------------------------------------------------- the shipped scatter diagram

# The source table's printed marginals (IACS Rec. No. 34 North Atlantic, per 100 000): row sums by Hs
# 0.5 ... 16.5 and column sums by Tz 1.5 ... 18.5, as printed (rounded to integers).
REC34_ROW_SUMS = [3050, 22575, 23810, 19128, 13289, 8328, 4806, 2586, 1309, 626, 285, 124, 51, 21, 8, 3, 1]
REC34_COLUMN_SUMS = [0, 0, 1, 165, 2091, 9280, 19922, 24879, 20870, 12898, 6245, 2479, 837, 247, 66, 16, 3, 1]
TP_PER_TZ = (1.25 * math.pi) ** 0.25  # Pierson-Moskowitz: Tp / Tz, the shipped file's conversion


def test_the_shipped_scatter_diagram_is_the_source_table():
    """It loads by name, its counts sum to 100 000 (the source's total), three entries equal the source,
    and its row and column sums round to the source's printed marginals (a check of the transcription
    that does not use the entries themselves)."""
    sc = A.load_scatter("iacs_rec34_north_atlantic")
    assert sc.weight_column == "count" and sc.hs.size == 17 * 18
    assert sc.source_sum == pytest.approx(1e5, abs=1e-6)  # sums of one-decimal numbers: float round-off only
    assert sc.probability.sum() == pytest.approx(1.0, abs=1e-12)
    counts = sc.probability * sc.source_sum
    tz = np.round(sc.tp / TP_PER_TZ, 3)

    def count(hs: float, tz_value: float) -> float:
        (k,) = np.nonzero((sc.hs == hs) & (tz == tz_value))[0]
        return float(counts[k])

    assert count(0.5, 6.5) == pytest.approx(1186.0, abs=1e-6)
    assert count(2.5, 8.5) == pytest.approx(7449.5, abs=1e-6)
    assert count(16.5, 10.5) == pytest.approx(0.1, abs=1e-9)
    rows = [round(counts[sc.hs == h].sum() + 1e-9) for h in np.arange(0.5, 17.0, 1.0)]
    cols = [round(counts[tz == t].sum() + 1e-9) for t in np.arange(1.5, 19.0, 1.0)]
    assert rows == REC34_ROW_SUMS
    assert cols == REC34_COLUMN_SUMS


@pytest.mark.parametrize("tz_value", [4.5, 8.5, 12.5])
def test_the_shipped_tp_has_the_pierson_moskowitz_zero_crossing_period(tz_value: float):
    """The file's Tp, put into the project's Pierson-Moskowitz spectrum, gives back the table's Tz =
    2 pi sqrt(m0 / m2), moments integrated numerically (the omega^-5 tail above 40 rad/s added in
    closed form). Tolerance 2e-5 relative: Tp is written to 4 decimals (<= 1e-5 relative) and the
    integration is converged to better than 1e-6."""
    from crane_model.sea.waves import pierson_moskowitz

    sc = A.load_scatter(A.BUILTIN_SCATTERS["iacs_rec34_north_atlantic"])
    (tp,) = {float(t) for t in sc.tp if abs(t / TP_PER_TZ - tz_value) < 1e-3}
    omega = np.linspace(1e-3, 40.0, 400_001)
    s = pierson_moskowitz(omega, 1.0, tp)
    m0 = np.trapezoid(s, omega)
    wp = 2 * math.pi / tp
    m2 = np.trapezoid(omega**2 * s, omega) + 5 / 16 * wp**4 / (2 * omega[-1] ** 2)
    assert 2 * math.pi * math.sqrt(m0 / m2) == pytest.approx(tz_value, rel=2e-5)


# --------------------------------------------------------------------------- the command


def test_the_command_writes_and_prints_annual_and_windows(sweep_dir: Path, tmp_path: Path, capsys):
    scatter = write(tmp_path / "s.csv", "hs,tp,probability\n0.5,7,0.2\n1.5,7,0.8\n")
    met = series(tmp_path / "m.csv", [1.0] * 5 + [2.0] + [1.0] * 4)
    status = main(["operability", str(sweep_dir), "--scatter", str(scatter), "--metocean", str(met),
                   "--duration", "6", "--contingency", "6"])
    out = capsys.readouterr().out
    assert status == 0
    assert "# rule: a scatter bin" in out and "DNV-ST-N001 (December 2023) Table 2-4" in out
    annual = (sweep_dir / "annual.csv").read_text().splitlines()
    assert annual[0] == "heading_deg,load_mass,hook_speed,percent_operable,percent_outside_grid"
    assert annual[1].startswith("180.0,10000.0,0.5,20.0")  # only (0.5, 7) is operable: 20 %
    assert annual[1] in out.splitlines()
    windows = (sweep_dir / "windows.csv").read_text().splitlines()
    assert windows[0].startswith("month,p_window,mean_wait_h")
    assert windows[1].startswith("1,0.25,inf,4,1,3,")
    assert len(windows) == 13


@pytest.mark.parametrize("extra, scatter_text, match", [
    ([], "hs,tp,probability\n1,6,0.7\n", "sum to 0.7"),
    ([], "hs,tp,p\n1,6,1\n", "missing column.*probability|unknown column"),
    (["--metocean", "m.csv"], "hs,tp,probability\n1,6,1\n", "go together"),
    (["--alpha", "0.7"], "hs,tp,probability\n1,6,1\n", "--alpha.*weather windows only"),
    (["--metocean", "m.csv", "--duration", "80", "--contingency", "10"], "hs,tp,probability\n1,6,1\n",
     "weather-restricted"),
    (["--metocean", "m.csv", "--duration", "6", "--contingency", "-1"], "hs,tp,probability\n1,6,1\n",
     "--contingency"),
])
def test_the_command_refuses_bad_input_with_one_line(sweep_dir: Path, tmp_path: Path, capsys, extra, scatter_text,
                                                    match):
    import re

    scatter = write(tmp_path / "s.csv", scatter_text)
    series(tmp_path / "m.csv", [1.0] * 6)
    extra = [str(tmp_path / e) if e == "m.csv" else e for e in extra]
    status = main(["operability", str(sweep_dir), "--scatter", str(scatter), *extra])
    err = capsys.readouterr().err.strip().splitlines()
    assert status == 2
    assert len(err) == 1 and err[0].startswith("crane-sim: error: ") and re.search(match, err[0]), err
    assert not (sweep_dir / "annual.csv").exists()


def test_the_command_refuses_a_directory_without_a_sweep(tmp_path: Path, capsys):
    scatter = write(tmp_path / "s.csv", "hs,tp,probability\n1,6,1\n")
    assert main(["operability", str(tmp_path / "nothing"), "--scatter", str(scatter)]) == 2
    assert "operability.csv" in capsys.readouterr().err


def test_bad_operability_tables_are_refused(tmp_path: Path, monkeypatch):
    head = "hs,tp,heading_deg,load_mass,hook_speed,operable,limiting\n"
    with pytest.raises(InputError, match="missing column.*limiting"):
        A.load_cells(write(tmp_path / "a.csv", "hs,tp,heading_deg,load_mass,hook_speed,operable\n1,6,0,1,1,True\n"))
    with pytest.raises(InputError, match="expected True or False"):
        A.load_cells(write(tmp_path / "b.csv", head + "1,6,0,1,1,maybe,\n"))
    with pytest.raises(InputError, match="given twice"):
        A.load_cells(write(tmp_path / "c.csv", head + "1,6,0,1,1,True,\n1,6,0,1,1,False,E\n"))
    with pytest.raises(InputError, match="not finite"):
        A.load_cells(write(tmp_path / "d.csv", head + "inf,6,0,1,1,True,\n"))
    # a cell that says operable but is undecided is not operable
    (panel,) = A.panels(A.load_cells(write(tmp_path / "e.csv", head + "1,6,0,1,1,True,U\n")))
    assert not panel.operable(0.5, 6.0)
    monkeypatch.setattr(A, "MAX_FILE_BYTES", 10)
    with pytest.raises(InputError, match="expected at most 10"):
        A.load_cells(tmp_path / "e.csv")


def test_several_loads_need_a_choice_for_windows(tmp_path: Path):
    head = "hs,tp,heading_deg,load_mass,hook_speed,operable,limiting\n"
    cells = write(tmp_path / "o.csv", head + "1,6,0,1000,0.5,True,\n1,6,0,2000,0.5,True,\n")
    panel_list = A.panels(A.load_cells(cells))
    with pytest.raises(InputError, match="--load-mass.*1000, 2000"):
        A.select_panels(panel_list)
    assert [p.load_mass for p in A.select_panels(panel_list, load_mass=2000.0)] == [2000.0]


def test_a_control_column_splits_the_panels(tmp_path: Path, capsys):
    """A sweep with a controller has one row per cell and control (docs/interfaces.md): the same cell
    with and without AHC is two panels, not a duplicate; annual.csv gains `control`; the windows need
    --control. Without AHC the (2, 6) cell fails: bin (1.5, 6) counts for ahc only."""
    head = "hs,tp,heading_deg,load_mass,hook_speed,control,operable,limiting\n"
    body = ("1,6,0,1000,0.5,none,True,\n2,6,0,1000,0.5,none,False,C\n"
            "1,6,0,1000,0.5,ahc,True,\n2,6,0,1000,0.5,ahc,True,\n")
    write(tmp_path / "operability.csv", head + body)
    scatter = write(tmp_path / "s.csv", "hs,tp,probability\n1.5,6,0.25\n0.5,6,0.75\n")
    assert main(["operability", str(tmp_path), "--scatter", str(scatter)]) == 0
    annual = (tmp_path / "annual.csv").read_text().splitlines()
    assert annual[0] == "heading_deg,load_mass,hook_speed,control,percent_operable,percent_outside_grid"
    assert annual[1].startswith("0.0,1000.0,0.5,ahc,100.0") and annual[2].startswith("0.0,1000.0,0.5,none,75.0")
    panel_list = A.panels(A.load_cells(tmp_path / "operability.csv"))
    with pytest.raises(InputError, match="--control.*ahc, none"):
        A.select_panels(panel_list)
    assert [p.control for p in A.select_panels(panel_list, control="ahc")] == ["ahc"]


def test_the_vectorised_limits_equal_the_rule_one_tp_at_a_time(sweep_dir: Path):
    """Panel.hs_limits (used on long series) gives Panel.hs_limit's value at every tp: on grid values,
    between them, within the grid tolerance, outside the grid and NaN."""
    (panel,) = A.panels(A.load_cells(sweep_dir / "operability.csv"))
    tps = np.array([4.0, 6.0, 6.0 + 1e-12, 6.5, 7.999999999999, 8.0, 9.3, 10.0, 10.5, math.nan])
    vector = panel.hs_limits(tps)
    scalar = np.array([panel.hs_limit(t) if math.isfinite(t) else math.nan for t in tps])
    assert np.array_equal(vector, scalar, equal_nan=True)
    assert vector[1] == 2.0 and vector[3] == 1.0 and math.isnan(vector[6])


# --------------------------------------------------------------------------- generated files


FIELDS = ["0", "1", "1.5", "6", "-1", "nan", "inf", "", "x", "1e400", "0.5", "2024-01-01T00:00Z", "True", "U",
          '"1,5"', "\x00", " 7 "]


def _generated_csv(draw, columns: list[str]) -> str:
    from hypothesis import strategies as st

    header = draw(st.lists(st.sampled_from(columns + ["extra", ""]), min_size=1, max_size=len(columns) + 1))
    rows = draw(st.lists(st.lists(st.sampled_from(FIELDS), min_size=len(header) - 1, max_size=len(header) + 1),
                         max_size=5))
    return "\n".join([",".join(header), *(",".join(r) for r in rows)]) + "\n"


def test_generated_files_give_a_result_or_one_error_line(tmp_path: Path, capsys):
    """Whatever the scatter, metocean and operability files hold, the command ends with status 0 or 2,
    no traceback, and a status of 2 comes with one `crane-sim: error:` line."""
    from fuzz_budget import examples, report
    from hypothesis import given, settings
    from hypothesis import strategies as st

    @settings(max_examples=examples(80, long=10_000), deadline=None)
    @given(data=st.data())
    def run(data):
        write(tmp_path / "operability.csv", data.draw(st.sampled_from([OPERABILITY, ""])) or _generated_csv(
            data.draw, ["hs", "tp", "heading_deg", "load_mass", "hook_speed", "operable", "limiting"]))
        scatter = write(tmp_path / "s.csv", _generated_csv(data.draw, ["hs", "tp", "probability", "count"]))
        met = write(tmp_path / "m.csv", _generated_csv(data.draw, ["time", "hs", "tp", "heading_deg"]))
        argv = ["operability", str(tmp_path), "--scatter", str(scatter)]
        if data.draw(st.booleans()):
            argv += ["--metocean", str(met), "--duration", data.draw(st.sampled_from(["6", "0", "100", "x"])),
                     "--contingency", data.draw(st.sampled_from(["6", "-1", "nan", "0"]))]
        code = main(argv)
        err = capsys.readouterr().err
        assert code in (0, 2), (argv, code)
        assert "Traceback" not in err
        if code == 2:
            lines = [line for line in err.splitlines() if line.strip()]
            assert lines and (lines[-1].startswith("crane-sim: error: ") or lines[0].startswith("usage: ")), err
        counts["inputs"] += 1
        counts["accepted" if code == 0 else "refused"] += 1

    counts = {"inputs": 0, "accepted": 0, "refused": 0}
    run()
    report("scatter, metocean and operability files", **counts)


def test_a_limit_below_the_alpha_table_is_not_workable_without_alpha(tmp_path: Path):
    """OP_LIM 0.5 m (below the table's 1 m column): no window, and a note saying why; with --alpha 0.9
    OP_WF = 0.45 m and hs 0.4 m is workable: every decidable start opens (T_R 6 h = 2 steps, 5 samples:
    k = 0..2 open, k = 3, 4 undecided)."""
    head = "hs,tp,heading_deg,load_mass,hook_speed,operable,limiting\n"
    write(tmp_path / "operability.csv", head + "0.5,6,0,1000,0.5,True,\n1.0,6,0,1000,0.5,False,E\n")
    panel_list = A.panels(A.load_cells(tmp_path / "operability.csv"))
    met = A.load_metocean(series(tmp_path / "m.csv", [0.4] * 5, start="2024-03-01T00:00Z"))
    op_lim = A.operational_limits(panel_list, met)
    assert op_lim.tolist() == [0.5] * 5
    res = A.weather_windows(met, op_lim, 3.0, 3.0)
    assert res.rows[2]["windows"] == 0 and any("OP_LIM < 1 m" in note for note in res.notes)
    res = A.weather_windows(met, op_lim, 3.0, 3.0, alpha=0.9)
    assert (res.rows[2]["starts"], res.rows[2]["windows"], res.rows[2]["censored"]) == (5, 3, 2)
    assert not any("OP_LIM < 1 m" in note for note in res.notes)
