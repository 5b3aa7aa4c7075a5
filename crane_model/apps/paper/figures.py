"""The paper's figures redrawn from our runs (PNG, 150 dpi).

Every figure puts the paper's cases on one plot per quantity, with the paper's
case names in the legend; the panels of a figure share their time axis.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from ...api.files import written_whole
from ..report import DPI, _pyplot
from .cases import ALL_FLEXIBLE, CONVERGENCE_SERIES, ONE_FLEXIBLE

__all__ = ["FIGURES", "convergence_figure", "section3_figures", "section4_figure"]

History = Mapping[str, np.ndarray]

# quantity -> (column, axis label, scale)
QUANTITIES = {
    "z": ("load_z", "load z [m]", 1.0),
    "az": ("load_az", r"load $\ddot{z}$ [m/s$^2$]", 1.0),
    "eta": ("dynamic_coefficient", r"dynamic coefficient $\eta$ [-]", 1.0),
    "force": ("hoist_rope_force", "hoist rope force $S_L$ [kN]", 1e-3),
}
# file stems, in the order the report shows them
FIGURES = (
    "fig07_load_z_and_acceleration", "fig08_dynamic_coefficient", "fig08_dynamic_coefficient_lift_off",
    "fig09_pedestal_flexible", "fig09_frame_flexible", "fig09_boom_flexible",
    "fig13_pedestal_models", "convergence",
)
LIFT_OFF_WINDOW = (2.0, 12.0)  # s: the zoom on the snatch
RIGID = {"color": "black", "linestyle": "--", "linewidth": 1.1}  # the rigid reference of every figure
SPECIAL = {"zast": {"color": "tab:red", "linestyle": ":", "linewidth": 1.8}}
CYCLE = ("tab:blue", "tab:orange", "tab:green", "tab:purple")


def _styles(cases: Sequence[str]) -> dict[str, dict]:
    styles, colors = {}, iter(CYCLE)
    for case in cases:
        if case in ("K0W0J0", "cyl_0"):
            styles[case] = RIGID
        elif case in SPECIAL:
            styles[case] = SPECIAL[case]
        else:
            styles[case] = {"color": next(colors), "linewidth": 1.1}
    return styles


def _plot_cases(ax, histories: Mapping[str, History], quantity: str) -> None:
    column, label, scale = QUANTITIES[quantity]
    for case, style in _styles(list(histories)).items():
        hist = histories[case]
        ax.plot(hist["time"], np.asarray(hist[column]) * scale, label=case, **style)
    ax.set_ylabel(label)
    ax.grid(True, alpha=0.4)


def _figure(histories: Mapping[str, History], quantities: Sequence[str], title: str, path: Path,
            window: tuple[float, float] | None = None) -> Path:
    plt = _pyplot()
    height = 2.6 * len(quantities) + 0.8
    fig, axes = plt.subplots(len(quantities), 1, figsize=(8.0, height), sharex=True, layout="constrained",
                             squeeze=False)
    axes = axes[:, 0]
    for letter, ax, quantity in zip("abcd", axes, quantities, strict=False):
        _plot_cases(ax, histories, quantity)
        if len(quantities) > 1:
            ax.set_title(f"{letter})", loc="left", fontsize="medium")
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=len(histories), fontsize="small")
    axes[-1].set_xlabel("time [s]")
    if window is not None:
        axes[-1].set_xlim(*window)
        for ax, quantity in zip(axes, quantities, strict=True):
            column, _, scale = QUANTITIES[quantity]
            lo, hi = [], []
            for hist in histories.values():
                sel = (hist["time"] >= window[0]) & (hist["time"] <= window[1])
                values = np.asarray(hist[column])[sel] * scale
                if values.size:
                    lo.append(values.min())
                    hi.append(values.max())
            if lo:
                pad = 0.05 * (max(hi) - min(lo) or 1.0)
                ax.set_ylim(min(lo) - pad, max(hi) + pad)
    else:
        end = max(float(h["time"][-1]) for h in histories.values())
        axes[-1].set_xlim(0.0, end)
    fig.suptitle(title)
    with written_whole(path) as partial:
        fig.savefig(partial, dpi=DPI)
    plt.close(fig)
    return path


def section3_figures(histories: Mapping[str, History], out_dir: str | os.PathLike) -> list[Path]:
    """Figs. 7, 8 (and its zoom on the lift-off) and 9 with its frame and boom companions.

    ``histories`` maps a discretization name to its section-3 history and must hold
    every case of ``ALL_FLEXIBLE`` and ``ONE_FLEXIBLE``.
    """

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    every = {case: histories[case] for case in ALL_FLEXIBLE}
    written = [
        _figure(every, ("z", "az"), "Fig. 7 analogue: all components flexible, lift from the deck",
                out / "fig07_load_z_and_acceleration.png"),
        _figure(every, ("eta",), r"Fig. 8 analogue: dynamic coefficient $\eta = S_L/(m_L g)$",
                out / "fig08_dynamic_coefficient.png"),
        _figure(every, ("z", "az", "eta"), "Figs. 7-8 around the lift-off",
                out / "fig08_dynamic_coefficient_lift_off.png", window=LIFT_OFF_WINDOW),
    ]
    for component, cases in ONE_FLEXIBLE.items():
        group = {case: histories[case] for case in cases}
        title = "Fig. 9 analogue" if component == "pedestal" else "Fig. 9 companion"
        written.append(_figure(group, ("z", "az", "eta"), f"{title}: only the {component} flexible",
                               out / f"fig09_{component}_flexible.png"))
    return written


def section4_figure(histories: Mapping[str, History], out_dir: str | os.PathLike) -> Path:
    """Fig. 13: load z and hoist rope force of the four pedestal models (paper case names)."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    return _figure(histories, ("z", "force"),
                   "Fig. 13 analogue: pedestal models, boom horizontal, base heave by eq. (38)",
                   out / "fig13_pedestal_models.png")


def convergence_figure(table: Mapping[str, Sequence[Mapping[str, float]]], out_dir: str | os.PathLike) -> Path:
    """Peak eta and the first two natural frequencies against the number of sdes.

    ``table`` maps a series (``CONVERGENCE_SERIES``) to its rows, each with ``n``,
    ``peak_eta``, ``f1`` and ``f2``.
    """
    plt = _pyplot()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    labels = {"pedestal": "pedestal only (KnW0J0)", "frame": "frame only (K0WnJ0)",
              "boom": "boom only (K0W0Jn)", "all": "all at once (KnWnJn)"}
    fig, axes = plt.subplots(3, 1, figsize=(8.0, 9.0), sharex=True, layout="constrained")
    rows_of = [("peak_eta", r"peak $\eta$ [-]"), ("f1", "1st natural frequency [Hz]"),
               ("f2", "2nd natural frequency [Hz]")]
    for ax, (key, label) in zip(axes, rows_of, strict=True):
        for color, series in zip(CYCLE, CONVERGENCE_SERIES, strict=True):
            rows = table.get(series, ())
            if rows:
                ax.plot([r["n"] for r in rows], [r[key] for r in rows], marker="o", markersize=4,
                        label=labels[series], color=color)
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.4)
    axes[0].legend(loc="best", fontsize="small")
    axes[-1].set_xlabel("number of sdes in the discretized component(s)")
    fig.suptitle("Convergence with the number of sdes (section-3 lift; frequencies with the load hanging)")
    path = out / "convergence.png"
    with written_whole(path) as partial:
        fig.savefig(partial, dpi=DPI)
    plt.close(fig)
    return path
