"""``crane-sim paper`` end to end (a short convergence study), its progress bar and its errors."""

from __future__ import annotations

import csv
import json
import re

import pytest

from crane_model.apps import cli
from crane_model.apps.paper import reproduce_paper
from crane_model.apps.paper.figures import FIGURES
from crane_model.apps.report import CSV_COLUMNS, csv_metadata_path
from crane_model.errors import InputError


@pytest.fixture(scope="module")
def paper_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("paper")
    assert cli.main(["paper", "--out", str(out), "--max-sdes", "2", "--no-progress"]) == 0
    return out


def test_every_figure_and_table_is_written(paper_dir):
    for stem in FIGURES:
        png = paper_dir / f"{stem}.png"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert png.stat().st_size > 20_000
    for name in ("section3_cases", "section4_cases", "table1", "timing", "convergence"):
        with open(paper_dir / f"{name}.csv") as f:
            rows = list(csv.DictReader(f))
        assert rows, name
    with open(paper_dir / "data" / "section3_K3W3J3.csv") as f:
        assert next(csv.reader(f)) == list(CSV_COLUMNS)
    with open(paper_dir / "convergence.csv") as f:
        rows = list(csv.DictReader(f))
    assert [(r["series"], r["n"]) for r in rows] == [(s, str(n)) for s in ("pedestal", "frame", "boom", "all")
                                                    for n in range(3)]


def test_every_csv_has_its_units_beside_it(paper_dir):
    """Each CSV's sidecar (CSV on the Web) names every header column, in order, with a unit."""
    csvs = sorted(paper_dir.rglob("*.csv"))
    assert len(csvs) >= 5 + 11
    for path in csvs:
        with open(path) as f:
            header = next(csv.reader(f))
        meta = json.loads(csv_metadata_path(path).read_text())
        assert meta["url"] == path.name
        columns = meta["tableSchema"]["columns"]
        assert [c["name"] for c in columns] == header, path
        for c in columns:
            assert c["dc:description"], (path, c)
            assert ("schema:unitText" in c) == (c["datatype"] == "number"), (path, c)
    timing = {c["name"]: c for c in json.loads(csv_metadata_path(paper_dir / "timing.csv").read_text())
              ["tableSchema"]["columns"]}
    assert timing["wall"]["schema:unitText"] == "s" and timing["case"]["datatype"] == "string"


def test_report(paper_dir):
    text = (paper_dir / "report.md").read_text()
    images = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", text)
    assert sorted(images) == sorted(f"{stem}.png" for stem in FIGURES)
    for image in images:
        assert (paper_dir / image).exists()
    for heading in ("## The paper's observations against ours", "## What we assumed where the paper is silent",
                    "### Table 1", "### Fig. 13", "### Computation times", "## Convergence"):
        assert heading in text
    for paper_time in ("1:23", "0:51", "1:25", "3:57"):
        assert paper_time in text
    assert "reeving of 2" in text
    # every verdict row is one of the two words, and there is one per claim discussed
    verdicts = re.findall(r"^\| (?:Figs?\.|Timing)[^|]*\| (agrees|does not agree) \|$", text, flags=re.M)
    assert len(verdicts) == 8
    assert text.count("**agrees**") + text.count("**does not agree**") == 8
    assert "nan" not in text.lower().replace("nano", "")


def test_timing_table(paper_dir):
    with open(paper_dir / "timing.csv") as f:
        rows = {r["case"]: r for r in csv.DictReader(f)}
    assert set(rows) == {"zast", "cyl_0", "cyl_1", "cyl_3"}
    assert {r["simulated"] for r in rows.values()} == {"40"}
    assert {r["step"] for r in rows.values()} == {"0.001"}
    assert float(rows["cyl_0"]["paper_wall"]) == 51.0
    for r in rows.values():
        assert int(r["runs"]) == 5
        assert 0.0 < float(r["wall"]) < 10.0


def test_bad_arguments(tmp_path, capsys):
    assert cli.main(["paper", "--part", "section5", "--out", str(tmp_path)]) == 2
    assert "invalid choice: 'section5'" in capsys.readouterr().err
    assert cli.main(["paper", "--max-sdes", "0", "--out", str(tmp_path)]) == 2
    with pytest.raises(InputError, match="`max_sdes`: out of range, got 30"):
        reproduce_paper(tmp_path, max_sdes=30)
    with pytest.raises(InputError, match="`parts`: unknown or empty"):
        reproduce_paper(tmp_path, parts=["figures"])
    with pytest.raises(InputError, match="`workers`"):
        reproduce_paper(tmp_path, workers=0)
    assert list(tmp_path.iterdir()) == []
