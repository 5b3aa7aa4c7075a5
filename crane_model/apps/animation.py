"""Pictures of a lift without any viewer: an animation of the crane and a still of the moment of peak eta.

``crane-sim run`` writes ``lift.gif`` (or ``lift.mp4``) and ``peak_eta.png`` next to its plots.  Each
picture has a side view (the vertical plane of the boom at the start), a top view and the dynamic
coefficient against time with the picture's moment marked.  Every point comes from the core:
:meth:`crane_model.Simulator.geometry` at the run's recorded states (``history["state"]``), so the
pictures are the simulated crane, not a sketch of it.

* The elastic deflections (of the pedestal, the frame and the boom: every sde coordinate) are
  magnified by ``magnify`` (default :data:`MAGNIFY`): a point is drawn at ``p0 + magnify (p - p0)``,
  where ``p0`` is the same point of the rigid crane (every sde angle 0, the same slew, luffing angle,
  base and deck).  The section-3 lift bends the boom head by 2-8 cm on a crane 66 m tall, invisible
  at scale 1.  The rigid crane is drawn faintly beneath.  The load is drawn where it is (its
  height against the deck is the point of a lift), so the rope from the magnified boom head to it
  leans by the magnified head deflection over the rope's length (under 2 deg in section 3).
* The load is a 2 m box standing on its point (the model's load is a point mass whose contact point
  is the box's bottom), the hoist rope drawn to the box's top; the supply-vessel deck is drawn as
  a ``DECK_SIZE`` rectangle about the landing spot (the model's deck is an unbounded plane) and the
  crane vessel as a ``VESSEL_SIZE`` one about the pedestal foot, both in their moving frames.
* Animation: one frame every ``round(1 / (fps * output_step))`` recorded rows, played at the
  speed of simulated time.  GIF by default: Pillow's writer comes with matplotlib (its own
  dependency), so it works wherever the ``plot`` extra is installed, and a GIF plays inline in a
  browser, a Markdown viewer and a README.  MP4 (``fmt="mp4"``) needs ffmpeg on the PATH
  (matplotlib's writer runs it) and is about ten times smaller.

matplotlib (the ``plot`` extra) is imported by the functions, never at module level.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from io import BytesIO
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InputError

__all__ = ["ANIMATION_FORMATS", "DECK_SIZE", "FPS", "MAGNIFY", "VESSEL_SIZE", "check_options", "check_writer",
           "frame_rows", "lift_pictures", "peak_row"]

MAGNIFY = 30.0  # drawn deflection / true deflection
FPS = 5.0  # frames per simulated second: the section-3 lift (40 s) in 201 frames, ~4 s to draw, ~1 MB
DECK_SIZE = (20.0, 12.0)  # m, the supply-vessel deck drawn (length along its x, width along its y)
VESSEL_SIZE = (24.0, 16.0)  # m, the crane vessel's deck drawn about the pedestal foot
HULL_DEPTH = 3.0  # m, the hulls drawn below both decks (side view)
LOAD_SIZE = 2.0  # m, the load's box (the ROS node's marker is a 2 m cube too)
ANIMATION_FORMATS = ("gif", "mp4")
WRITERS = {"gif": "pillow", "mp4": "ffmpeg"}
MAX_FPS = 50.0  # a GIF's delay is counted in 1/100 s: 50 fps is the finest that plays at its speed
MAX_MAGNIFY = 1000.0
MAX_FRAMES = 1200  # ~25 s of drawing and ~6 MB of GIF: the section-3 lift's 40 s at 5 fps is 201
DPI_ANIMATION = 80
DPI_STILL = 120
SIZE = (10.0, 6.4)  # in


def check_options(fps: float, magnify: float, fmt: str) -> None:
    """Refuse bad picture options naming the option, the value and what is allowed."""
    if not (isinstance(fps, (int, float)) and math.isfinite(fps) and 0 < fps <= MAX_FPS):
        raise InputError(f"`animation_fps`: out of range, got {fps!r}; expected a number > 0 and <= {MAX_FPS:g}")
    if not (isinstance(magnify, (int, float)) and math.isfinite(magnify) and 1 <= magnify <= MAX_MAGNIFY):
        raise InputError(f"`magnify`: out of range, got {magnify!r}; expected a number from 1 to {MAX_MAGNIFY:g}")
    if fmt not in ANIMATION_FORMATS:
        raise InputError(f"`animation_format`: unknown, got {fmt!r}; expected one of: {', '.join(ANIMATION_FORMATS)}")


def check_writer(fmt: str) -> None:
    """Refuse a format whose writer is not installed (mp4 without ffmpeg); needs matplotlib."""
    from matplotlib import animation  # the `plot` extra

    if fmt != "gif" and not animation.writers.is_available(WRITERS[fmt]):
        raise InputError(f"`animation_format`: {fmt} needs {WRITERS[fmt]} on the PATH, which is not installed; "
                         f"expected gif (Pillow, always there with matplotlib) or no animation")


def frame_rows(time: np.ndarray, fps: float, duration: float | None = None) -> tuple[np.ndarray, float]:
    """The recorded rows an animation at ``fps`` frames per simulated second shows (every
    ``stride``-th row from the first, up to ``duration`` s after it; default the whole run) and the
    frame rate that plays them at the speed of simulated time (``1 / (stride * output_step)``).
    At most ``MAX_FRAMES``: a longer stretch gets a larger stride (fewer frames per second)."""
    time = np.asarray(time, dtype=float)
    if len(time) < 2:
        return np.arange(len(time)), fps
    step = float(time[1] - time[0])
    stride = max(1, round(1.0 / (fps * step)))
    end = len(time) if duration is None else int(np.searchsorted(time, time[0] + duration + 0.5 * step))
    end = max(1, end)
    stride = max(stride, math.ceil((end - 1) / (MAX_FRAMES - 1)))  # a long run: fewer frames per second
    return np.arange(0, end, stride), 1.0 / (stride * step)


def peak_row(history: Mapping[str, np.ndarray]) -> int:
    """The row of the largest dynamic coefficient (the first, if it repeats)."""
    return int(np.nanargmax(np.asarray(history["dynamic_coefficient"], dtype=float)))


# --------------------------------------------------------------------------- geometry of a picture


def _sde_coordinates(model: Any) -> np.ndarray:
    """Indices of the sde angles: the structure's coordinates but the luffing angle psi."""
    return np.array([i for i in range(model.n_struct) if i != model.i_psi], dtype=int)


def _rectangle(origin: np.ndarray, axes: np.ndarray, size: tuple[float, float]) -> np.ndarray:
    """The four corners (4 x 3) of a rectangle in the plane of ``axes``' first two columns."""
    a, b = 0.5 * size[0] * axes[:, 0], 0.5 * size[1] * axes[:, 1]
    return np.array([origin - a - b, origin + a - b, origin + a + b, origin - a + b])


class _Posed:
    """The points of one picture at a recorded state, deflections magnified, in {0}."""

    def __init__(self, sim: Any, state: np.ndarray, t: float, magnify: float, sde: np.ndarray):
        geo = sim.geometry(state, t)
        rigid_state = np.array(state, dtype=float)
        rigid_state[sde] = 0.0
        rigid = sim.geometry(rigid_state, t)

        def drawn(key: str) -> np.ndarray:
            return rigid[key] + magnify * (geo[key] - rigid[key])

        self.t = t
        self.parents = geo["element_parent"]
        self.elements, self.rigid_elements = drawn("elements"), rigid["elements"]
        self.head, self.rigid_head = drawn("head"), rigid["head"]
        self.apex, self.drum, self.luff_drum = drawn("apex"), drawn("drum"), drawn("luff_drum")
        self.hook = geo["hook"]
        self.deck = _rectangle(geo["deck"], geo["deck_rotation"], DECK_SIZE)
        self.deck_normal = geo["deck_rotation"][:, 2]
        self.vessel = _rectangle(geo["base"], geo["base_rotation"], VESSEL_SIZE)
        self.vessel_normal = geo["base_rotation"][:, 2]

    def structure(self, rigid: bool = False) -> np.ndarray:
        """The structure as one polyline: every element joined to its parent, the last one to the
        boom head; NaN rows split the segments."""
        pos, head = (self.rigid_elements, self.rigid_head) if rigid else (self.elements, self.head)
        rows = []
        for b, p in enumerate(self.parents):
            if p >= 0:
                rows += [pos[p], pos[b], [np.nan] * 3]
        rows += [pos[-1], head]
        return np.array(rows)


class _Views:
    """Side view (horizontal along the boom at the start, z) and top view (x, y) of the points."""

    def __init__(self, first: _Posed):
        foot = first.elements[0]
        reach = first.rigid_head[:2] - foot[:2]
        length = float(np.hypot(*reach))
        self.foot = foot
        self.along = np.array([*(reach / length), 0.0]) if length > 1e-6 else np.array([1.0, 0.0, 0.0])

    def side(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        p = np.atleast_2d(points)
        return (p - self.foot) @ self.along, p[:, 2]

    @staticmethod
    def top(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        p = np.atleast_2d(points)
        return p[:, 0], p[:, 1]


_CUBE = np.array([[x, y, z] for x in (-0.5, 0.5) for y in (-0.5, 0.5) for z in (0.0, 1.0)])


def _box(hook: np.ndarray) -> np.ndarray:
    """The corners of the load's box: a cube of ``LOAD_SIZE`` standing on the load's point."""
    return hook + LOAD_SIZE * _CUBE


def _hull(deck: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """The deck's corners and the same corners ``HULL_DEPTH`` below it: the vessel's block."""
    return np.vstack([deck, deck - HULL_DEPTH * normal])


def _background_artist() -> type:
    from matplotlib.artist import Artist  # the `plot` extra (the class is made when a lift is drawn)

    class Background(Artist):
        """A saved region of the canvas, put back first at every draw (what blitting does)."""

        def __init__(self, region: Any):
            super().__init__()
            self.region = region
            self.set_zorder(-1e9)

        def draw(self, renderer: Any) -> None:
            renderer.restore_region(self.region)

    return Background


def _Background(region: Any) -> Any:  # noqa: N802  (a class, made when matplotlib is imported)
    return _background_artist()(region)


class _Scene:
    """The figure and its artists; :meth:`show` moves them to one picture."""

    def __init__(self, plt: Any, posed: list[_Posed], history: Mapping[str, np.ndarray], dpi: float):
        from matplotlib.patches import Polygon  # the `plot` extra

        self.views = _Views(posed[0])
        self.fig = fig = plt.figure(figsize=SIZE, dpi=dpi)
        # fixed margins (in figure fractions) rather than a layout engine: the same figure every run,
        # and no layout pass (a constrained layout costs as much as 50 frames)
        grid = fig.add_gridspec(2, 2, height_ratios=(3.2, 1.0), width_ratios=(1.15, 1.0), left=0.07, right=0.985,
                                bottom=0.075, top=0.91, wspace=0.18, hspace=0.3)
        self.ax_side, self.ax_top = fig.add_subplot(grid[0, 0]), fig.add_subplot(grid[0, 1])
        self.ax_eta = fig.add_subplot(grid[1, :])
        self.artists: dict[str, dict[str, Any]] = {}
        for name, ax, project in (("side", self.ax_side, self.views.side), ("top", self.ax_top, self.views.top)):
            art = {
                "vessel": ax.add_patch(Polygon(np.zeros((4, 2)), closed=True, fc="0.80", ec="0.45", lw=0.8)),
                "deck": ax.add_patch(Polygon(np.zeros((4, 2)), closed=True, fc="#9ec5e8", ec="#3a6e9e", lw=0.8)),
                "rigid": ax.plot([], [], color="0.6", lw=1.0, ls="--", label="rigid crane")[0],
                "structure": ax.plot([], [], color="#d98c1a", lw=2.6, solid_capstyle="round",
                                     label="crane (deflections magnified)")[0],
                "luff": ax.plot([], [], color="#5a5a9e", lw=0.9, label="luffing rope")[0],
                "hoist": ax.plot([], [], color="0.15", lw=0.9, label="hoist rope")[0],
                "load": ax.add_patch(Polygon(np.zeros((4, 2)), closed=True, fc="#c0392b", ec="0.1", lw=0.8)),
            }
            art["project"] = project
            self.artists[name] = art
            ax.set_aspect("equal", adjustable="box")
            ax.grid(True, alpha=0.3)
        self.ax_side.set_xlabel("horizontal, along the boom at the start [m]")
        self.ax_side.set_ylabel("z [m]")
        self.ax_side.set_title("side view", fontsize="small")
        self.ax_top.set_xlabel("x [m]")
        self.ax_top.set_ylabel("y [m]")
        self.ax_top.set_title("top view", fontsize="small")
        self.ax_top.legend(handles=[self.artists["side"][k] for k in ("structure", "rigid", "luff", "hoist")],
                           loc="upper left", fontsize="x-small", framealpha=0.85)
        self._limits(posed)
        t, eta = np.asarray(history["time"]), np.asarray(history["dynamic_coefficient"])
        self.ax_eta.plot(t, eta, color="0.25", lw=1.0)
        self.ax_eta.set_xlim(float(t[0]), float(t[-1]))
        self.ax_eta.set_xlabel("time [s]")
        self.ax_eta.set_ylabel(r"$\eta$ [-]")
        self.ax_eta.grid(True, alpha=0.3)
        self.cursor = self.ax_eta.axvline(float(t[0]), color="#c0392b", lw=1.0)
        self.dot = self.ax_eta.plot([], [], "o", color="#c0392b", ms=4)[0]
        self.clock = self.ax_eta.text(0.995, 0.95, "", transform=self.ax_eta.transAxes, ha="right", va="top",
                                      fontsize="small", family="monospace",
                                      bbox={"fc": "white", "ec": "none", "alpha": 0.8, "pad": 1.5})
        self.time, self.eta = t, eta

    def moving(self) -> list[Any]:
        """The artists a picture moves (:meth:`show`): all the others are the same in every frame."""
        return [*(a for art in self.artists.values() for k, a in art.items() if k != "project"),
                self.cursor, self.dot, self.clock]

    def freeze(self) -> None:
        """Draw what is the same in every frame once, as one image behind the rest, and hide it:
        a frame then draws the moving artists over that image (10x faster than the axes, ticks and
        texts every frame, which is most of the drawing)."""
        moving = self.moving()
        for a in moving:
            a.set_visible(False)
        canvas = self.fig.canvas
        canvas.draw()
        self.fig.add_artist(_Background(canvas.copy_from_bbox(self.fig.bbox)))
        for a in moving:
            a.set_visible(True)
        for ax in (self.ax_side, self.ax_top, self.ax_eta):
            ax.set_axis_off()  # spines, ticks, tick labels and grid
            ax.patch.set_visible(False)
            ax.set_title("")  # an axes with a title places it at every frame from its tick labels
            for a in (*ax.lines, *ax.patches, *ax.texts, *ax.collections):
                if a not in moving:
                    a.set_visible(False)
            if ax.get_legend() is not None:
                ax.get_legend().set_visible(False)
        self.fig.suptitle("")

    def _limits(self, posed: list[_Posed]) -> None:
        """Axis limits that hold every picture of the animation (the same in every frame)."""
        for name, ax in (("side", self.ax_side), ("top", self.ax_top)):
            project = self.artists[name]["project"]
            xs, ys = [], []
            for p in posed:
                for pts in (p.structure(), p.structure(True), _hull(p.deck, p.deck_normal),
                            _hull(p.vessel, p.vessel_normal), _box(p.hook), p.drum, p.luff_drum):
                    x, y = project(pts)
                    xs.append(x), ys.append(y)
            x, y = np.concatenate(xs), np.concatenate(ys)
            lo, hi = np.array([np.nanmin(x), np.nanmin(y)]), np.array([np.nanmax(x), np.nanmax(y)])
            span = hi - lo
            if name == "top":  # a crane seen from above is a line: the same span both ways, centred
                lo, span = 0.5 * (lo + hi) - 0.5 * span.max(), np.full(2, span.max())
            pad = 0.04 * span.max()
            ax.set_xlim(lo[0] - pad, lo[0] + span[0] + pad)
            ax.set_ylim(lo[1] - pad, lo[1] + span[1] + pad)

    def show(self, p: _Posed, eta: float) -> list[Any]:
        changed = []
        for name in ("side", "top"):
            art = self.artists[name]
            project = art["project"]
            for key, pts in (("structure", p.structure()), ("rigid", p.structure(True)),
                             ("hoist", np.array([p.drum, p.apex, p.head, p.hook + [0.0, 0.0, LOAD_SIZE]])),
                             ("luff", np.array([p.luff_drum, p.apex, p.head]))):
                art[key].set_data(*project(pts))
            for key, pts in (("vessel", _hull(p.vessel, p.vessel_normal)), ("deck", _hull(p.deck, p.deck_normal)),
                             ("load", _box(p.hook))):
                xy = np.column_stack(project(pts))
                art[key].set_xy(_outline(xy))
            changed += [art[k] for k in ("structure", "rigid", "hoist", "luff", "vessel", "deck", "load")]
        self.cursor.set_xdata([p.t, p.t])
        self.dot.set_data([p.t], [eta])
        self.clock.set_text(f"t = {p.t:7.2f} s   eta = {eta:.4f}")
        return [*changed, self.cursor, self.dot, self.clock]


def _turn(o: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    """The z of (a - o) x (b - o): > 0 a left turn."""
    return float((a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]))


def _outline(xy: np.ndarray) -> np.ndarray:
    """The convex outline of projected points (a box or a hull seen from one side or from above)."""
    pts = np.unique(np.round(xy, 9), axis=0)
    if len(pts) < 3:
        return xy
    pts = pts[np.lexsort((pts[:, 1], pts[:, 0]))]

    def half(points: np.ndarray) -> list[np.ndarray]:
        out: list[np.ndarray] = []
        for q in points:
            while len(out) >= 2 and _turn(out[-2], out[-1], q) <= 0:
                out.pop()
            out.append(q)
        return out

    lower, upper = half(pts), half(pts[::-1])
    return np.array(lower[:-1] + upper[:-1])


# --------------------------------------------------------------------------- files


def _gif_writer(fps: float) -> Any:
    """matplotlib's movie-writer interface over Pillow, with one palette for every frame.

    matplotlib's own ``PillowWriter`` finds a new 256-colour palette for every frame (Pillow's median
    cut), which costs more than drawing the frame; a lift's frames share their colours (the same
    figure, the same artists), so the first frame's palette serves them all, and mapping onto a
    fixed palette, undithered, is 30x faster."""
    # the `plot` extra: matplotlib, and Pillow, which it depends on
    from matplotlib.animation import AbstractMovieWriter
    from PIL import Image

    class GifWriter(AbstractMovieWriter):
        def setup(self, fig: Any, outfile: Any, dpi: float | None = None) -> None:
            super().setup(fig, outfile, dpi=dpi)
            self.frames: list[Any] = []
            self.palette = None

        def grab_frame(self, **savefig_kwargs: Any) -> None:
            buf = BytesIO()
            self.fig.savefig(buf, **{**savefig_kwargs, "format": "rgba", "dpi": self.dpi})
            image = Image.frombuffer("RGBA", self.frame_size, buf.getbuffer(), "raw", "RGBA", 0, 1).convert("RGB")
            if self.palette is None:
                self.palette = image.quantize(256)
            self.frames.append(image.quantize(palette=self.palette, dither=Image.Dither.NONE))

        def finish(self) -> None:
            # a GIF counts its delays in 1/100 s: frame_rows' rates (1 / (stride x output step)) fit
            self.frames[0].save(self.outfile, save_all=True, append_images=self.frames[1:],
                                duration=round(1000.0 / self.fps), loop=0)

    return GifWriter(fps=fps)


def _pyplot() -> Any:
    import matplotlib  # the `plot` extra

    matplotlib.use("Agg")  # files only, never a display
    import matplotlib.pyplot as plt  # the `plot` extra, after the back end is chosen

    return plt


def _posed(sim: Any, history: Mapping[str, np.ndarray], rows: np.ndarray, magnify: float) -> list[_Posed]:
    if "state" not in history:
        raise KeyError("history lacks `state`: run with record_state=True (and keep_state for run_in_slices)")
    sde = _sde_coordinates(sim.model)
    return [_Posed(sim, history["state"][r], float(history["time"][r]), magnify, sde) for r in rows]


def _title(label: str, magnify: float) -> str:
    return f"{label}: deflections of pedestal, frame and boom drawn x{magnify:g}"


def lift_pictures(sim: Any, history: Mapping[str, np.ndarray], out_dir: str | os.PathLike, label: str, *,
                  animate: bool = True, fps: float = FPS, magnify: float = MAGNIFY, fmt: str = "gif",
                  duration: float | None = None) -> list[Path]:
    """``crane-sim run``'s pictures of ``history`` (a run of ``sim`` recorded with its states) in
    ``out_dir``: ``peak_eta.png``, the crane at the moment of peak eta, whose ``Description`` text
    chunk says when (``K1W1J1: peak eta 1.2741 at t = 3.720 s; deflections x30``, for scripts and
    tests), and with ``animate`` ``lift.<fmt>``, the frames of :func:`frame_rows`.  Both are drawn
    on one figure with the same axes (those that hold every frame), so the still is the
    animation's picture at the peak.  Raises InputError for a bad option, and for ``mp4`` without
    ffmpeg."""
    from matplotlib import animation  # the `plot` extra

    check_options(fps, magnify, fmt)
    if animate:
        check_writer(fmt)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    time = np.asarray(history["time"], dtype=float)
    peak = peak_row(history)
    rows, play_fps = frame_rows(time, fps, duration if animate else 0.0)
    # the axes' limits hold the whole run (200 rows of it), so the still is the same with or without the animation
    every = np.arange(0, len(time), max(1, len(time) // 200))
    shown = np.unique(np.r_[rows, peak, every]).astype(int)
    posed = dict(zip(shown.tolist(), _posed(sim, history, shown, magnify), strict=True))
    eta = np.asarray(history["dynamic_coefficient"], dtype=float)
    plt = _pyplot()
    t_peak = float(time[peak])
    scene = _Scene(plt, list(posed.values()), history, dpi=DPI_ANIMATION)
    try:
        scene.fig.suptitle(f"{_title(label, magnify)}; peak eta {eta[peak]:.4f} at t = {t_peak:.3f} s",
                           fontsize="medium")
        scene.show(posed[peak], float(eta[peak]))
        paths = [out / "peak_eta.png"]
        scene.fig.savefig(paths[0], dpi=DPI_STILL, metadata={
            "Title": "crane at peak dynamic coefficient",
            "Description": f"{label}: peak eta {eta[peak]:.4f} at t = {t_peak:.3f} s; deflections x{magnify:g}"})
        if animate:
            scene.fig.suptitle(_title(label, magnify), fontsize="medium")
            scene.freeze()
            paths.append(out / f"lift.{fmt}")
            writer = _gif_writer(play_fps) if fmt == "gif" else animation.writers[WRITERS[fmt]](fps=play_fps)
            # the writer's own loop (what FuncAnimation.save does, without its extra redraw of every frame)
            with writer.saving(scene.fig, paths[1], dpi=DPI_ANIMATION):
                for r in rows:
                    scene.show(posed[int(r)], float(eta[r]))
                    writer.grab_frame()
    finally:
        plt.close(scene.fig)
    return paths
