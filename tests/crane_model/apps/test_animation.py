"""``crane-sim run``'s pictures of the lift: the animation (GIF) and the still of the moment of peak eta,
and the geometry they are drawn from (``Simulator.geometry``)."""

from __future__ import annotations

import re

import numpy as np
import pytest
from PIL import Image

from crane_model.api.build import build_simulator
from crane_model.api.scenarios import SCENARIOS
from crane_model.apps import animation, cli

T_END = 4.5  # s: past the section-3 lift-off (3.56 s) and peak eta (3.72 s)
FPS = 4.0


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("lift")
    assert cli.main(["run", "--discretization", "K1W1J1", "--t-end", str(T_END), "--out", str(out),
                     "--no-progress", "--animation-fps", str(FPS)]) == 0
    return out


def test_run_writes_the_animation_with_one_frame_per_fps_at_simulated_speed(run_dir):
    gif = Image.open(run_dir / "lift.gif")
    # independent count: one frame every 1 / FPS s of simulated time from t = 0 to T_END inclusive
    assert gif.n_frames == int(T_END * FPS + 1e-9) + 1
    assert gif.info["duration"] == pytest.approx(1000.0 / FPS, abs=10)  # GIF delays are whole 1/100 s
    assert gif.size == (round(animation.SIZE[0] * animation.DPI_ANIMATION),
                        round(animation.SIZE[1] * animation.DPI_ANIMATION))


def test_the_still_shows_the_moment_of_peak_eta(run_dir):
    data = np.loadtxt(run_dir / "results.csv", delimiter=",", skiprows=1)
    header = (run_dir / "results.csv").read_text().partition("\n")[0].split(",")
    eta = data[:, header.index("dynamic_coefficient")]
    t_peak = data[int(np.argmax(eta)), 0]
    still = Image.open(run_dir / "peak_eta.png")
    found = re.search(r"peak eta ([0-9.]+) at t = ([0-9.]+) s; deflections x([0-9.]+)", still.text["Description"])
    assert found, still.text
    assert float(found[2]) == pytest.approx(t_peak, abs=5e-4)  # printed with 3 decimals
    assert float(found[1]) == pytest.approx(eta.max(), abs=5e-5)
    assert float(found[3]) == animation.MAGNIFY
    assert 3.5 < t_peak < T_END  # the lift-off's peak, not the end of the run


def test_no_animation_keeps_the_still(tmp_path):
    assert cli.main(["run", "--discretization", "K0W0J0", "--t-end", "0.5", "--out", str(tmp_path), "--no-progress",
                     "--no-animation"]) == 0
    assert (tmp_path / "peak_eta.png").is_file()
    assert not (tmp_path / "lift.gif").exists()


@pytest.mark.parametrize(("option", "value", "key"), [("--animation-fps", "60", "animation_fps"),
                                                      ("--magnify", "0.5", "magnify")])
def test_bad_picture_options_are_refused_before_the_run(tmp_path, capsys, option, value, key):
    assert cli.main(["run", "--t-end", "0.5", "--out", str(tmp_path), option, value]) == 2
    err = capsys.readouterr().err
    assert f"`{key}`" in err and value in err
    assert not (tmp_path / "results.csv").exists()


def test_mp4_is_written_with_ffmpeg_and_refused_before_the_run_without_it(tmp_path, capsys):
    from matplotlib import animation as mpl_animation

    status = cli.main(["run", "--t-end", "0.5", "--out", str(tmp_path), "--animation-format", "mp4"])
    if mpl_animation.writers.is_available("ffmpeg"):
        assert status == 0 and (tmp_path / "lift.mp4").stat().st_size > 0
    else:
        assert status == 2 and "ffmpeg" in capsys.readouterr().err
        assert not (tmp_path / "results.csv").exists()


def test_frame_rows_play_at_simulated_speed():
    t = np.arange(401) * 0.01
    rows, fps = animation.frame_rows(t, 5.0)
    assert rows[1] == 20 and rows[-1] == 400 and fps == pytest.approx(5.0)
    rows, fps = animation.frame_rows(t, 7.0)  # 1/7 s is not a whole number of rows: 14 rows, 7.14 fps
    assert np.all(np.diff(rows) == 14) and fps == pytest.approx(1 / 0.14)
    rows, _ = animation.frame_rows(t, 5.0, duration=1.0)
    assert rows.tolist() == [0, 20, 40, 60, 80, 100]
    rows, fps = animation.frame_rows(np.arange(100_001) * 0.01, 5.0)  # 1000 s: 5001 frames asked
    assert len(rows) <= animation.MAX_FRAMES and rows[-1] >= 100_000 - (rows[1] - rows[0])
    assert fps == pytest.approx(1.0 / (0.01 * rows[1]))


def test_geometry_of_the_frames():
    """The moving frames of ``geometry`` against what the spec and the outputs say independently, and the
    rigid crane the pictures magnify from: every sde angle 0 leaves the pedestal vertical over its foot."""
    sc = SCENARIOS["paper_section3"]
    sim = build_simulator({**sc.params, "discretization": "K1W1J1"})
    hist = sim.run(0.3, output_step=0.1, schedule=list(sc.schedule), record_state=True)
    model = sim.model
    for row in range(len(hist["time"])):
        y, t = hist["state"][row], float(hist["time"][row])
        geo = sim.geometry(y, t)
        assert geo["deck"][2] == pytest.approx(model.spec.deck.height, abs=1e-12)  # a motionless deck
        np.testing.assert_allclose(geo["deck_rotation"], np.eye(3), atol=1e-12)
        assert geo["base"][2] == pytest.approx(hist["base_heave"][row], abs=1e-9)  # eq. (33)'s heave
        np.testing.assert_allclose(geo["elements"][0], geo["base"], atol=1e-12)  # the pedestal foot
        np.testing.assert_allclose(geo["base_rotation"] @ geo["base_rotation"].T, np.eye(3), atol=1e-12)
        posed = animation._Posed(sim, y, t, 1.0, animation._sde_coordinates(model))
        np.testing.assert_allclose(posed.elements, geo["elements"], atol=1e-12)  # x1: as simulated
        n_pedestal = model.discretization.pedestal + 2  # its rigid elements and the king frame's joint
        np.testing.assert_allclose(posed.rigid_elements[:n_pedestal, :2], 0.0, atol=1e-9)
        big = animation._Posed(sim, y, t, 30.0, animation._sde_coordinates(model))
        np.testing.assert_allclose(big.head - posed.rigid_head, 30.0 * (geo["head"] - posed.rigid_head),
                                   rtol=1e-9, atol=1e-9)
