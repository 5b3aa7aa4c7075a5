"""Where the vessels of a sweep are: footprints, the overlap check (refused before any case runs, naming both
vessels), the deck height of the lift, and the example sweeps' landing spot under the boom head."""

from __future__ import annotations

import copy
import math
import tomllib
import warnings
from pathlib import Path

import numpy as np
import pytest

import crane_model as cm
from crane_model.api.build import model_for
from crane_model.apps.sweep.case import _spec_with_deck
from crane_model.apps.sweep.sweep_file import SweepFileError, Vessel, expand_cases, load_sweep, parse_sweep
from crane_model.kernels.layout import Par
from crane_model.sea import geometry
from crane_model.sea.vessel import load_raos, write_raos_csv

ROOT = Path(__file__).resolve().parents[3]
EXAMPLES = [ROOT / "examples" / "sweeps" / name for name in ("demo.toml", "target_k3w3j3.toml")]


def test_overlap_of_rectangles_against_hand_cases():
    """Two 2 x 2 squares 1.5 m apart overlap by 0.5 m; 2.5 m apart they do not; touching edges (2 m) is not
    an overlap; a square turned 45 deg (half-diagonal sqrt 2 = 1.414) centred 2.5 m away reaches x = 1.086 > 1,
    apart, though its bounding box (x from 1.086) would say the same, while centred 2.3 m away its tip reaches
    x = 0.886, inside the first square (|y| < 0.114 there), an overlap only through the tip.  Centred at
    (2.2, 2.2) its bounding box overlaps the first square (x and y from 0.786) but its nearest edge is the
    line x + y = 2.986, beyond the corner (1, 1) at x + y = 2: apart (a bounding-box test would fail here)."""
    square = geometry.footprint(Vessel("psv"), geometry.Hull(2.0, 2.0, 0.0))

    def moved(x, heading=0.0, y=0.0):
        return geometry.footprint(Vessel("psv", location=(x, y), heading_deg=heading), geometry.Hull(2.0, 2.0, 0.0))

    assert geometry.overlap(square, moved(1.5)) and not geometry.overlap(square, moved(2.5))
    assert not geometry.overlap(square, moved(2.0))
    assert not geometry.overlap(square, moved(2.5, 45.0)) and geometry.overlap(square, moved(2.3, 45.0))
    assert not geometry.overlap(square, moved(2.2, 45.0, 2.2)) and geometry.overlap(square, moved(1.6, 45.0, 1.6))


def test_footprint_corners_in_the_crane_frame():
    """The PSV (80 x 18 m) with its bow along +y (heading 90) at (53.58, 25): x from 44.58 to 62.58, y from -15
    to 65; a point (-25, 0) of its axes at (53.58, 0)."""
    psv = Vessel("psv", point=(-25.0, 0.0, 1.5), location=(53.58, 25.0), heading_deg=90.0)
    corners = np.array(geometry.footprint(psv, geometry.hull_of(psv)))
    assert corners[:, 0].min() == pytest.approx(44.58) and corners[:, 0].max() == pytest.approx(62.58)
    assert corners[:, 1].min() == pytest.approx(-15.0) and corners[:, 1].max() == pytest.approx(65.0)
    assert geometry.to_frame0(psv, psv.point[:2]) == pytest.approx((53.58, 0.0))


def _example(path: Path) -> dict:
    return tomllib.loads(path.read_text())


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.name)
def test_the_example_sweeps_put_the_landing_spot_under_the_boom_head(path):
    """Both example files load without a geometry note (both hulls known, apart), the pedestal foot at {0}'s
    origin, the decks at their hulls' freeboards (PSV 1.5 m, barge 4 m: the lift's deck at -2.5 m in {0}), and
    the landing spot within 1 m of the boom head of the crane the file names, at slew 0 on that deck."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sweep = load_sweep(path)
    assert sweep.notes == ()
    crane, supply = sweep.crane_vessel, sweep.supply_vessel
    assert geometry.foot_offset(crane) < 1e-9
    hulls = geometry.hull_of(crane), geometry.hull_of(supply)
    assert not geometry.overlap(geometry.footprint(crane, hulls[0]), geometry.footprint(supply, hulls[1]))
    assert (crane.point[2], supply.point[2]) == (hulls[0].freeboard, hulls[1].freeboard) == (4.0, 1.5)
    assert supply.point[0] == -25.0  # the aft cargo deck, not midship
    deck = geometry.deck_height(crane, supply)
    assert deck == -2.5
    case = expand_cases(sweep)[0]
    model = model_for(_spec_with_deck(case.spec, deck), case.discretization)
    assert model.kernel.par[Par.DECK_HEIGHT] == -2.5
    out = cm.Simulator(model, load_start="deck", base_motion="none", load_mass=case.load_mass).outputs()
    landing = geometry.to_frame0(supply, supply.point[:2])
    assert math.dist(landing, (out["boom_head_x"], out["boom_head_y"])) < 1.0
    assert out["load_z"] == pytest.approx(deck, abs=0.02)  # resting on the deck, pressed m g / k = 0.01 m in


def test_overlapping_hulls_are_refused_naming_both_vessels():
    """The old demo geometry: the PSV's reference point 53.6 m ahead of the barge's, both heading 0: the
    footprints overlap by 46.4 m x 18 m.  Refused when the file loads, before any case, naming both."""
    data = _example(EXAMPLES[0])
    data["crane_vessel"] = {"raos": "crane_vessel", "point": [0.0, 0.0, 4.0]}
    data["supply_vessel"] = {"raos": "psv", "point": [0.0, 0.0, 1.5], "location": [53.6, 0.0]}
    with pytest.raises(SweepFileError) as caught:
        parse_sweep(data, base=EXAMPLES[0].parent)
    message = str(caught.value)
    assert "crane_vessel" in message and "supply_vessel" in message and "overlap" in message
    # 100.6 m ahead it is clear by 0.6 m (half-lengths 60 + 40 = 100 m) and loads
    data["supply_vessel"]["location"] = [100.6, 0.0]
    assert parse_sweep(data, base=EXAMPLES[0].parent).notes == ()


def test_a_pedestal_foot_off_the_crane_frame_origin_is_refused():
    data = _example(EXAMPLES[0])
    data["crane_vessel"]["location"] = [0.0, 0.0]
    with pytest.raises(SweepFileError, match=r"crane_vessel.location.*not at the crane frame's origin"):
        parse_sweep(data, base=EXAMPLES[0].parent)


def test_an_rao_file_without_dimensions_skips_the_check_and_says_so(tmp_path):
    """An RAO file's hull is unknown: the overlap check is skipped with a note (and a warning); with length,
    beam and freeboard in its table it is checked (here: overlapping, refused)."""
    write_raos_csv(load_raos("psv"), tmp_path / "boat.csv")
    data = copy.deepcopy(_example(EXAMPLES[0]))
    data["supply_vessel"].update(raos="boat.csv", location=[0.0, 0.0])  # on top of the barge
    with pytest.warns(UserWarning, match="overlap not checked.*supply_vessel"):
        sweep = parse_sweep(data, base=tmp_path)
    assert len(sweep.notes) == 1 and "supply_vessel" in sweep.notes[0]
    data["supply_vessel"].update(length=80.0, beam=18.0, freeboard=1.5)
    with pytest.raises(SweepFileError, match="overlap"):
        parse_sweep(data, base=tmp_path)


@pytest.mark.parametrize("key, value, piece", [("length", -1.0, "(0, 1000] m"), ("beam", "wide", "not a number"),
                                               ("freeboard", 200.0, "[-50, 100] m")])
def test_bad_hull_dimensions_are_refused(key, value, piece):
    data = _example(EXAMPLES[0])
    data["supply_vessel"][key] = value
    with pytest.raises(SweepFileError) as caught:
        parse_sweep(data, base=EXAMPLES[0].parent)
    assert f"supply_vessel.{key}" in str(caught.value) and piece in str(caught.value)


def test_a_lift_the_crane_cannot_start_is_refused_before_any_case():
    """case.check_lift_geometry: the example sweeps pass; a deck 300 m below the pedestal foot needs more
    hoist rope than the drum holds (refused naming supply_vessel.point); the PSV moved 10 m along +x puts
    the landing spot 10 m from under the boom head (refused naming supply_vessel.location)."""
    from crane_model.apps.sweep.case import check_lift_geometry

    for path in EXAMPLES:
        check_lift_geometry(load_sweep(path))
    data = _example(EXAMPLES[0])
    data["supply_vessel"]["point"] = [-25.0, 0.0, -300.0]
    with pytest.raises(SweepFileError, match=r"supply_vessel.point.*cannot start the lift"):
        check_lift_geometry(parse_sweep(data, base=EXAMPLES[0].parent))
    data = _example(EXAMPLES[0])
    data["supply_vessel"]["location"] = [63.58, 25.0]
    with pytest.raises(SweepFileError, match=r"supply_vessel.location.*10 m from under the boom head"):
        check_lift_geometry(parse_sweep(data, base=EXAMPLES[0].parent))
