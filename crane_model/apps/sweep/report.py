"""What a sweep's operability table is shown as: the heat map (``operability.png``), ``report.md`` and
README's generated block.  The verdict itself is :mod:`crane_model.apps.sweep.operability`'s; this module only
presents its cells (one dict per cell, the keys of :data:`crane_model.apps.sweep.columns.CELL_COLUMNS`; a key
the verdict does not give is shown as ``-``).

``python -m crane_model.apps.sweep.report --readme README.md DIR`` rewrites README's block between
``<!-- operability:begin -->`` and ``<!-- operability:end -->`` from ``DIR/operability.csv``;
``--docs docs/sweep.md`` rewrites docs/sweep.md's column lists from :mod:`crane_model.apps.sweep.columns`.

Numpy and the standard library at module level; matplotlib (the ``plot`` extra) only for the heat map.
"""

from __future__ import annotations

import argparse
import csv
import math
import re
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ...sea import standards
from . import operability, statistics
from .columns import CASE_COLUMNS, CELL_COLUMNS, markdown_columns

__all__ = ["LETTERS", "heat_map_figure", "markdown_table", "plot_heat_map", "readme_block", "read_operability_csv",
           "replace_between", "write_report"]

# The letters of docs/sweep.md ("What DIR holds"), in the verdict's order.
LETTERS = {"F": "a case failed", "N": "no lift-off", "E": "eta above design / alpha",
           "C": "re-contact", "S": "slack or low tension", "H": "hook too slow", "O": "offlead above limit",
           "L": "sidelead above limit", "U": "undecided (more seeds needed)"}

README_BEGIN, README_END = "<!-- operability:begin -->", "<!-- operability:end -->"
DOCS_MARKERS = {"cases": ("<!-- columns:cases:begin -->", "<!-- columns:cases:end -->"),
                "cells": ("<!-- columns:cells:begin -->", "<!-- columns:cells:end -->")}


def _number(cell: Mapping[str, Any], name: str) -> float:
    value = cell.get(name)
    if value is None or value == "" or isinstance(value, bool):
        return math.nan
    return float(value)


def _fmt(cell: Mapping[str, Any], name: str, digits: int = 3) -> str:
    value = _number(cell, name)
    return "-" if math.isnan(value) else f"{value:.{digits}f}"


def _limit_eta(criteria: Any) -> float:
    return criteria.design_dynamic_coefficient / criteria.alpha


def _verdict(cell: Mapping[str, Any]) -> str:
    """``ok``, or the limiting letter (``U``: undecided)."""
    return "ok" if _is_true(cell.get("operable")) else str(cell.get("limiting") or "?")


def _is_true(value: Any) -> bool:
    """A verdict flag from a cell dict (bool, numpy bool) or read back from CSV (``"True"``)."""
    return value == "True" if isinstance(value, str) else value is not None and bool(value)


def _panels(cells: Sequence[Mapping[str, Any]]) -> dict[tuple, list[Mapping[str, Any]]]:
    panels: dict[tuple, list[Mapping[str, Any]]] = {}
    for cell in cells:
        panels.setdefault((cell["heading_deg"], cell["load_mass"], cell["hook_speed"]), []).append(cell)
    return panels


def heat_map_figure(cells: Sequence[Mapping[str, Any]], criteria: Any) -> Any:
    """The heat map as a matplotlib Figure: Hs rows x Tp columns per (heading, load mass, hook speed)
    panel.  Colour: the characteristic eta's upper confidence bound over the limit design / alpha
    (grey: no value); on every cell its verdict (``ok`` or the limiting letter) in white with a dark
    outline, legible on any colour; ``U`` cells (undecided) hatched and framed, failed cells framed in
    black; the letters' legend underneath."""
    import matplotlib  # the `plot` extra: a sweep writes its tables without it

    matplotlib.use("Agg")
    # the `plot` extra, after the back end is chosen
    import matplotlib.patheffects as effects
    import matplotlib.pyplot as plt
    from matplotlib.patches import Patch, Rectangle

    limit = _limit_eta(criteria)
    panels = _panels(cells)
    fig, axes = plt.subplots(1, max(len(panels), 1), figsize=(1.5 + 4.8 * max(len(panels), 1), 5.8),
                             squeeze=False)
    fig.subplots_adjust(bottom=0.3, top=0.9)
    # grey: the cell has no characteristic value (no lift-off, failed cases)
    cmap = matplotlib.colormaps["RdYlGn_r"].with_extremes(bad="0.65")
    outline = [effects.withStroke(linewidth=3, foreground="black")]
    image = None
    for ax, ((heading, mass, speed), members) in zip(axes[0], panels.items(), strict=False):
        hs = sorted({c["hs"] for c in members})
        tp = sorted({c["tp"] for c in members})
        grid = np.full((len(hs), len(tp)), np.nan)
        for c in members:
            grid[hs.index(c["hs"]), tp.index(c["tp"])] = _number(c, "eta_characteristic_upper") / limit
        image = ax.imshow(np.ma.masked_invalid(grid), origin="lower", cmap=cmap, vmin=0.5, vmax=1.5,
                          aspect="auto")
        for c in members:
            i, j = hs.index(c["hs"]), tp.index(c["tp"])
            verdict = _verdict(c)
            if verdict == "U":
                ax.add_patch(Rectangle((j - 0.5, i - 0.5), 1, 1, fill=False, hatch="///", edgecolor="black",
                                       linewidth=2.5))
            elif verdict != "ok":
                ax.add_patch(Rectangle((j - 0.46, i - 0.46), 0.92, 0.92, fill=False, edgecolor="black",
                                       linewidth=1.5))
            ax.text(j, i + 0.08, verdict, ha="center", va="center", fontsize=16, fontweight="bold",
                    color="white", path_effects=outline)
            ratio = grid[i, j]
            label = "-" if math.isnan(ratio) else f"{ratio:.2f}"
            if verdict == "U" and c.get("undecided"):
                label += f" ({c['undecided']}?)"  # what more seeds would have to decide
            ax.text(j, i - 0.3, label, ha="center", va="center",
                    fontsize=8, color="black", bbox={"boxstyle": "round,pad=0.15", "facecolor": "white",
                                                     "edgecolor": "none", "alpha": 0.85})
        ax.set_xticks(range(len(tp)), [f"{v:g}" for v in tp])
        ax.set_yticks(range(len(hs)), [f"{v:g}" for v in hs])
        ax.set_xlabel("Tp (s)")
        ax.set_ylabel("Hs (m)")
        ax.set_title(f"heading {heading:g} deg, {mass:g} kg, {speed:g} m/s", fontsize=9)
    if image is not None:
        fig.colorbar(image, ax=axes[0].tolist(), label="characteristic eta, upper bound / (design / alpha)")
    handles = [Patch(facecolor="none", edgecolor="none", label=f"{k}: {v}") for k, v in LETTERS.items()
               if k != "U"]  # the letters are their own symbols: no swatch
    handles.append(Patch(facecolor="white", edgecolor="black", hatch="///", label=f"U: {LETTERS['U']}"))
    handles.append(Patch(facecolor="0.65", edgecolor="black", label="grey: no eta value"))
    fig.legend(handles=handles, loc="lower left", ncol=3, fontsize=8, frameon=False,
               title="ok: operable; else the first failing criterion (small: the colour's value; "
                     "after a U the undecided letters)",
               title_fontsize=8, handlelength=1.2)
    return fig


def plot_heat_map(cells: Sequence[Mapping[str, Any]], path: Path, criteria: Any) -> Path:
    """:func:`heat_map_figure` saved as a PNG at ``path``."""
    import matplotlib.pyplot as plt  # the `plot` extra (heat_map_figure chose the back end)

    fig = heat_map_figure(cells, criteria)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _with_upper(cell: Mapping[str, Any], name: str) -> str:
    return f"{_fmt(cell, name, 2)} ({_fmt(cell, name + '_upper', 2)})"


TABLE_HEAD = ("Hs (m)", "Tp (s)", "heading (deg)", "load (kg)", "hook (m/s)", "seeds", "eta mean", "eta MPM",
              "eta max", "eta char.", "eta char. upper", "P(re-contact) (upper)", "P(slack) (upper)",
              "P(low tension) (upper)", "v_hook required (m/s)", "offlead (deg)", "sidelead (deg)",
              "EN 13852-1 psi", "DNV factor", "result")


def markdown_table(cells: Sequence[Mapping[str, Any]]) -> str:
    """One row per cell with the contract's cell columns (module docstring); ``-`` for a value missing."""
    lines = ["| " + " | ".join(TABLE_HEAD) + " |", "|" + "---|" * len(TABLE_HEAD)]
    for c in cells:
        if _is_true(c.get("operable")):
            result = "operable"
        else:
            others = [f"{what} {letters}" for what, letters in (("failed", c.get("failed")),
                                                                 ("undecided", c.get("undecided"))) if letters]
            result = f"**{c.get('limiting') or '?'}**" + (f" ({'; '.join(others)})" if others else "")
        values = [f"{_number(c, 'hs'):g}", f"{_number(c, 'tp'):g}", f"{_number(c, 'heading_deg'):g}",
                  f"{_number(c, 'load_mass'):g}", f"{_number(c, 'hook_speed'):g}", str(c.get("seeds", "-")),
                  _fmt(c, "eta_mean"), _fmt(c, "eta_mpm"), _fmt(c, "eta_max"), _fmt(c, "eta_characteristic"),
                  _fmt(c, "eta_characteristic_upper"), _with_upper(c, "p_recontact"), _with_upper(c, "p_slack"),
                  _with_upper(c, "p_low_tension"), _fmt(c, "v_hook_required", 2), _fmt(c, "max_offlead_deg", 2),
                  _fmt(c, "max_sidelead_deg", 2), _fmt(c, "psi_en13852"), _fmt(c, "dnv_dynamic_factor"), result]
        lines.append("| " + " | ".join(values) + " |")
    return "\n".join(lines) + "\n"


def _doc_block(module: Any) -> str:
    """A module's docstring as a markdown quote (the implementation's own statement, not a paraphrase)."""
    text = (module.__doc__ or "").strip()
    return "\n".join("> " + line if line else ">" for line in text.splitlines()) + "\n"


def _seeds_used(cells: Sequence[Mapping[str, Any]]) -> str:
    seeds = [int(_number(c, "seeds")) for c in cells if not math.isnan(_number(c, "seeds"))]
    if not seeds:
        return "none"
    return f"{min(seeds)}" if min(seeds) == max(seeds) else f"{min(seeds)} to {max(seeds)} (per cell in the table)"


def write_report(cells: Sequence[Mapping[str, Any]], criteria: Any, settings: Mapping[str, Any],
                 path: Path, heat_map: str | None = "operability.png") -> Path:
    """``report.md``: the verdicts, the method and the settings, the standards as implemented, the table."""

    confidence = getattr(criteria, "confidence", None)
    undecided = sum(_verdict(c) == "U" for c in cells)
    parts = ["# Operability\n",
             f"{sum(_is_true(c.get('operable')) for c in cells)} of {len(cells)} cells operable, "
             f"{undecided} undecided (`U`: the seeds could not decide a criterion either way; never operable).\n"]
    if heat_map:
        parts.append(f"![operability heat map]({heat_map})\n")
    parts += ["## Method\n", *_method(operability, criteria),
              f"- Confidence: {_value(confidence)} (every bound below is one-sided at it).",
              f"- Seeds used per cell: {_seeds_used(cells)}; seed policy: {settings.get('seeds', '-')} "
              "(the same seeds in every sea state; a seed fixes its sea, so a rerun gives the same rows).",
              f"- The eta limit: design dynamic coefficient / alpha = {criteria.design_dynamic_coefficient:g} / "
              f"{criteria.alpha:g} = {_limit_eta(criteria):.4g}; leads in degrees: offlead "
              f"{criteria.max_offlead_deg:g} deg, sidelead {criteria.max_sidelead_deg:g} deg.\n",
              "Letters: " + "; ".join(f"`{k}` {v}" for k, v in LETTERS.items()) + ".\n",
              "### The statistics as implemented (crane_model.apps.sweep.statistics)\n", _doc_block(statistics),
              "## Standards\n",
              "The standards' values beside the simulated eta (`psi_en13852`, `dnv_dynamic_factor`, the "
              "required hook speeds), with the clauses as crane_model.sea.standards states them:\n",
              _doc_block(standards),
              "## Settings\n"]
    parts += [f"- {name}: {value}" for name, value in settings.items()]
    parts += ["", "## Table\n", "Probabilities: the fraction of the lifts, its upper bound in brackets.\n",
              markdown_table(cells)]
    path.write_text("\n".join(parts))
    return path


def _method(verdict: Any, criteria: Any) -> list[str]:
    """The verdict's own statement of its method (``operability.method(criteria)``: the Gumbel fit, the
    characteristic quantile, the bound's method, Clopper-Pearson, the decision rule, the values used),
    or, from a verdict without one, its module docstring; quoted, not paraphrased, so it cannot drift."""
    method = getattr(verdict, "method", None)
    if callable(method):
        return [method(criteria)]
    return ["The verdict as crane_model.apps.sweep.operability states it:\n", _doc_block(verdict)]


def _value(value: Any) -> str:
    return "(not set)" if value is None else f"{value:g}" if isinstance(value, float) else str(value)


def read_operability_csv(path: Path) -> list[dict[str, Any]]:
    """``operability.csv`` back as cells: numbers as floats (``seeds`` as int), ``True``/``False`` as
    bools, an empty field as None, letters as text."""
    def value(name: str, text: str) -> Any:
        column = CELL_COLUMNS.get(name)
        if text in ("", "None", "nan"):
            return None
        if text in ("True", "False"):
            return text == "True"
        if column is not None and column.type == "string":
            return text
        try:
            number = float(text)
        except ValueError:
            return text
        return int(number) if column is not None and column.type == "int64" else number

    with open(path, newline="") as f:
        return [{k: value(k, v) for k, v in row.items()} for row in csv.DictReader(f)]


def readme_block(cells: Sequence[Mapping[str, Any]]) -> str:
    """README's table: per (heading, load, hook speed) an Hs x Tp grid of verdicts (``ok`` or the
    limiting letter) with the characteristic eta's upper bound and the seeds used."""
    parts = []
    for (heading, mass, speed), members in _panels(cells).items():
        hs = sorted({c["hs"] for c in members})
        tp = sorted({c["tp"] for c in members})
        by = {(c["hs"], c["tp"]): c for c in members}
        parts.append(f"Heading {heading:g} deg, {mass:g} kg, hook {speed:g} m/s. Each cell: the verdict (`ok`, "
                     f"the limiting letter, or `U` with the letters the seeds left undecided), then the "
                     f"characteristic eta's upper bound and the seeds used.\n")
        parts.append("| Hs [m] \\ Tp [s] | " + " | ".join(f"{t:g}" for t in tp) + " |")
        parts.append("|---|" + "---|" * len(tp))
        for h in hs:
            row = []
            for t in tp:
                c = by.get((h, t))
                row.append("" if c is None else f"{_cell_text(c)}; {_fmt(c, 'eta_characteristic_upper', 2)}; "
                                                f"{c.get('seeds', '-')} seeds")
            parts.append(f"| {h:g} | " + " | ".join(row) + " |")
        parts.append("")
    return "\n".join(parts)


def _cell_text(cell: Mapping[str, Any]) -> str:
    verdict = _verdict(cell)
    undecided = str(cell.get("undecided") or "")
    return f"U ({', '.join(undecided)} undecided)" if verdict == "U" and undecided else verdict


def replace_between(text: str, begin: str, end: str, body: str) -> str:
    """``text`` with what is between the markers ``begin`` and ``end`` replaced by ``body``."""
    pattern = re.compile(re.escape(begin) + r"\n.*?" + re.escape(end), re.DOTALL)
    if not pattern.search(text):
        raise ValueError(f"the markers {begin} ... {end} are not in the file")
    return pattern.sub(lambda _: f"{begin}\n{body.rstrip()}\n{end}", text, count=1)


def between(text: str, begin: str, end: str) -> str:
    """What is between the markers (without them)."""
    match = re.search(re.escape(begin) + r"\n(.*?)" + re.escape(end), text, re.DOTALL)
    if match is None:
        raise ValueError(f"the markers {begin} ... {end} are not in the file")
    return match.group(1)


def docs_blocks() -> dict[str, str]:
    """docs/sweep.md's generated column lists, by marker name."""
    return {"cases": markdown_columns(CASE_COLUMNS), "cells": markdown_columns(CELL_COLUMNS)}


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m crane_model.apps.sweep.report",
                                     description="Rewrite the generated blocks of README.md and docs/sweep.md.")
    parser.add_argument("--readme", nargs=2, metavar=("README", "DIR"),
                        help="README's operability block from DIR/operability.csv")
    parser.add_argument("--docs", metavar="SWEEP_MD", help="docs/sweep.md's column lists")
    args = parser.parse_args(argv)
    if not (args.readme or args.docs):
        parser.error("nothing to do: give --readme README DIR and/or --docs SWEEP_MD")
    if args.readme:
        readme, out_dir = Path(args.readme[0]), Path(args.readme[1])
        block = readme_block(read_operability_csv(out_dir / "operability.csv"))
        readme.write_text(replace_between(readme.read_text(), README_BEGIN, README_END, block))
    if args.docs:
        docs = Path(args.docs)
        text = docs.read_text()
        for name, body in docs_blocks().items():
            text = replace_between(text, *DOCS_MARKERS[name], body)
        docs.write_text(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
