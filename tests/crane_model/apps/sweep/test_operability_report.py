"""The sweep's presentation (crane_model.apps.sweep.report): the heat map marks every cell legibly and sets
undecided cells apart, report.md states the method and the standards' clauses, docs/sweep.md's column
lists are the metadata table's, and README's operability table is a fresh run of the stated sweep."""

from __future__ import annotations

import math
import tomllib
from pathlib import Path

import pytest

from crane_model.apps.sweep import operability as verdict
from crane_model.apps.sweep import report
from crane_model.apps.sweep.columns import CELL_COLUMNS
from crane_model.apps.sweep.sweep_file import Criteria
from crane_model.sea import standards

ROOT = Path(__file__).resolve().parents[4]
README_SWEEP = ROOT / "examples" / "sweeps" / "readme.toml"
DEMO = ROOT / "examples" / "sweeps" / "demo.toml"
CRITERIA = Criteria(design_dynamic_coefficient=1.6, max_offlead_deg=6.0, max_sidelead_deg=3.0, alpha=1.0)

# (hs, tp) -> (verdict, eta_characteristic_upper): every letter kind, an undecided cell, a cell without eta
VERDICTS = {(1.0, 6.0): ("ok", 1.2), (1.0, 8.0): ("ok", 1.4), (1.0, 10.0): ("U", 1.55), (2.0, 6.0): ("E", 1.9),
            (2.0, 8.0): ("C", 1.45), (2.0, 10.0): ("U", 1.7), (3.0, 6.0): ("N", math.nan), (3.0, 8.0): ("O", 1.3),
            (3.0, 10.0): ("H", 1.5)}


def contract_cells() -> list[dict]:
    """Cells with only the contract's cell keys (docs/sweep.md, operability.csv), no verdict extras."""
    cells = []
    for (hs, tp), (mark, upper) in VERDICTS.items():
        cells.append({"hs": hs, "tp": tp, "heading_deg": 180.0, "load_mass": 1e4, "hook_speed": 0.5, "seeds": 20,
                      "eta_mean": upper - 0.1, "eta_mpm": upper - 0.08, "eta_max": upper + 0.1,
                      "eta_characteristic": upper - 0.05, "eta_characteristic_upper": upper, "p_recontact": 0.05,
                      "p_recontact_upper": 0.18, "p_slack": 0.0, "p_slack_upper": 0.109, "p_low_tension": 0.0,
                      "p_low_tension_upper": 0.109, "v_hook_required": 0.42, "max_offlead_deg": 11.459,
                      "max_sidelead_deg": 0.6, "psi_en13852": 1.87, "dnv_dynamic_factor": 1.68,
                      "operable": mark == "ok", "limiting": "" if mark == "ok" else mark})
    return cells


def test_the_heat_map_marks_every_cell_and_sets_undecided_cells_apart():
    import matplotlib.pyplot as plt
    from matplotlib.patches import Rectangle

    fig = report.heat_map_figure(contract_cells(), CRITERIA)
    try:
        ax = fig.axes[0]
        image = ax.images[0]
        grid = image.get_array()
        hs, tp = [1.0, 2.0, 3.0], [6.0, 8.0, 10.0]
        for (h, t), (mark, upper) in VERDICTS.items():
            i, j = hs.index(h), tp.index(t)
            if math.isnan(upper):
                assert grid.mask[i, j]  # drawn in the colour map's "bad" grey, not as a value
            else:  # the colour is the upper bound over the limit design / alpha = 1.6
                assert grid[i, j] == pytest.approx(upper / 1.6, rel=1e-12)
            # the verdict written on the cell, white with a dark outline (legible on any colour)
            texts = [x for x in ax.texts if x.get_text() == mark and x.get_position() == pytest.approx((j, i + 0.08))]
            assert len(texts) == 1, (h, t, mark)
            assert texts[0].get_color() == "white" and texts[0].get_path_effects()
        hatched = {(round(r.get_y() + 0.5), round(r.get_x() + 0.5)) for r in ax.patches
                   if isinstance(r, Rectangle) and r.get_hatch()}
        assert hatched == {(0, 2), (1, 2)}  # exactly the two U cells (Hs 1 and 2 at Tp 10)
        legend = " ".join(t.get_text() for t in fig.legends[0].get_texts())
        for letter in "FNECSHOLU":
            assert f"{letter}: " in legend
    finally:
        plt.close(fig)


def test_the_heat_map_is_written(tmp_path):
    path = report.plot_heat_map(contract_cells(), tmp_path / "operability.png", CRITERIA)
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_report_md_states_the_method_the_seeds_and_the_standards_clauses(tmp_path):
    path = report.write_report(contract_cells(), CRITERIA, {"seeds": "20 (0..19)"}, tmp_path / "report.md")
    text = path.read_text()
    for phrase in ("Seeds used per cell: 20", "seed policy: 20 (0..19)", "1.6 / 1 = 1.6", "offlead 6 deg",
                   "`U` undecided", "- Confidence: "):
        assert phrase in text, phrase
    # the method as the verdict states it (its method(criteria), else its docstring), quoted whole
    if callable(getattr(verdict, "method", None)):
        assert verdict.method(CRITERIA) in text
        for phrase in ("maximum likelihood", "Clopper-Pearson", "confidence bound"):
            assert phrase in text, phrase
    else:
        for line in verdict.__doc__.strip().splitlines():
            assert ("> " + line if line else ">") in text
    # the standards' clauses quoted from crane_model.sea.standards itself, not restated
    for line in standards.__doc__.strip().splitlines():
        assert ("> " + line if line else ">") in text
    assert "2 of 9 cells operable, 2 undecided" in text


def test_the_markdown_table_has_the_contract_columns_and_tolerates_missing_keys():
    cells = contract_cells()
    table = report.markdown_table(cells)
    lines = table.splitlines()
    assert len(lines) == 2 + len(cells)
    head = [h.strip() for h in lines[0].strip("|").split("|")]
    assert head == list(report.TABLE_HEAD)
    row = [v.strip() for v in lines[2].strip("|").split("|")]
    by = dict(zip(head, row, strict=True))
    assert by["offlead (deg)"] == "11.46" and by["eta char. upper"] == "1.200"  # degrees, as given
    assert by["P(re-contact) (upper)"] == "0.05 (0.18)" and by["result"] == "operable"
    with_letters = dict(cells[3], failed="EO", undecided="C")
    assert report.markdown_table([with_letters]).splitlines()[2].endswith("| **E** (failed EO; undecided C) |")
    # a cell without the optional keys (before the verdict's extras exist, or a verdict that drops one)
    bare = {k: cells[3][k] for k in ("hs", "tp", "heading_deg", "load_mass", "hook_speed", "operable", "limiting")}
    row = [v.strip() for v in report.markdown_table([bare]).splitlines()[2].strip("|").split("|")]
    # seeds, the five etas; three probabilities with their bounds; v_hook, two leads, psi, DNV
    assert row[5:-1] == ["-"] * 6 + ["- (-)"] * 3 + ["-"] * 5 and row[-1] == "**E**"


def test_operability_csv_reads_back_as_the_cells(tmp_path):
    cells = contract_cells()
    verdict.write_operability_csv(cells, tmp_path / "operability.csv")
    back = report.read_operability_csv(tmp_path / "operability.csv")
    for got, want in zip(back, cells, strict=True):
        for name, value in want.items():
            if isinstance(value, float) and math.isnan(value):
                assert got[name] is None or math.isnan(got[name])
            elif name == "limiting" and value == "":
                assert got[name] is None  # an empty field: no limiting criterion
            else:
                assert got[name] == value and type(got[name]) is type(value), name


def test_replace_between_keeps_the_rest_and_refuses_missing_markers():
    text = "a\n<!-- x:begin -->\nold\n<!-- x:end -->\nb\n"
    assert report.replace_between(text, "<!-- x:begin -->", "<!-- x:end -->", "new\n") == (
        "a\n<!-- x:begin -->\nnew\n<!-- x:end -->\nb\n")
    with pytest.raises(ValueError, match="markers"):
        report.replace_between("a\n", "<!-- x:begin -->", "<!-- x:end -->", "new")


def test_docs_sweep_md_lists_every_column_of_the_metadata_table():
    text = (ROOT / "docs" / "sweep.md").read_text()
    for name, body in report.docs_blocks().items():
        assert report.between(text, *report.DOCS_MARKERS[name]) == body, (
            f"docs/sweep.md's {name} columns differ from crane_model.apps.sweep.columns: run "
            f"python -m crane_model.apps.sweep.report --docs docs/sweep.md")
    assert set(CELL_COLUMNS) >= {"eta_characteristic_upper", "p_low_tension_upper", "operable", "limiting"}


def test_the_readme_sweep_has_the_demos_vessels_and_criteria():
    """README's table stands for the demo: the same vessels, sea and criteria, fewer cells."""
    small, demo = (tomllib.loads(p.read_text()) for p in (README_SWEEP, DEMO))
    for section in ("sea", "crane_vessel", "supply_vessel", "criteria"):
        assert small.get(section) == demo.get(section), section
    assert small["sweep"]["discretization"] == demo["sweep"]["discretization"]
    for axis in ("heading_deg", "load_mass"):
        assert small["sweep"]["grid"][axis] == demo["sweep"]["grid"][axis], axis


def test_readme_operability_table_is_a_fresh_run_of_the_stated_sweep(tmp_path):
    """README's block equals the stated commands' output (crane-sim sweep examples/sweeps/readme.toml,
    then python -m crane_model.apps.sweep.report --readme README.md DIR), the same API path run now: 120 lifts,
    about 15 s of one core once the kernels are compiled."""
    from crane_model.apps.sweep.run import run_sweep
    from crane_model.apps.sweep.sweep_file import expand_cases, load_sweep

    readme = (ROOT / "README.md").read_text()
    assert "crane-sim sweep examples/sweeps/readme.toml --out demo/readme-sweep" in readme
    assert "python -m crane_model.apps.sweep.report --readme README.md demo/readme-sweep" in readme
    sweep = load_sweep(README_SWEEP)  # what `crane-sim sweep` does, in one process
    run_sweep(expand_cases(sweep), tmp_path, sweep=sweep, serial=True)
    fresh = report.readme_block(report.read_operability_csv(tmp_path / "operability.csv"))
    assert report.between(readme, report.README_BEGIN, report.README_END) == fresh.rstrip() + "\n", (
        "README's operability table is stale: rerun the two commands above it")
    # and the command-line entry point writes the same block
    copy = tmp_path / "README.md"
    copy.write_text(readme)
    assert report.main(["--readme", str(copy), str(tmp_path)]) == 0
    assert copy.read_text() == readme
