"""``report.md`` of ``crane-sim verify``: a summary table, then a section per check with its figures.

The figures are PNG files next to the report, drawn with matplotlib (the `plot` extra); without it the
report is written all the same and says that the plots were left out.
"""

from __future__ import annotations

import datetime as dt
import os
import platform
import re
from collections.abc import Sequence
from pathlib import Path

from ..._version import __version__
from ...api.files import written_whole
from ..report import DPI, _pyplot
from .core import CheckResult, Figure

TITLE = "# Verification report: offshore-crane-sim against independent references"
SUMMARY_HEADER = ("check", "reference", "tolerance", "measured", "verdict")
PLOT_EXTRA_NOTE = ("Plots left out: they need the `plot` extra (matplotlib): "
                   "pip install 'offshore-crane-sim[plot]'.")


def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def _anchor(result: CheckResult) -> str:
    return re.sub(r"[^a-z0-9_ -]", "", f"{result.title} ({result.name})".lower()).replace(" ", "-")


def summary_rows(markdown: str) -> list[tuple[str, ...]]:
    """The rows of the summary table of a written report: (name, reference, tolerance, verdict) each;
    what stays the same from one machine and run to the next (not the measured figures, not timing)."""
    rows = []
    for line in markdown.splitlines():
        match = re.match(r"^\| \[`(\w+)`\]\(#[^)]*\) \| (.*) \|$", line)
        if match:
            cells = [c.replace("\\|", "|") for c in re.split(r"(?<!\\) \| ", match.group(2))]
            rows.append((match.group(1), cells[0], cells[1], cells[3]))
    return rows


def expected_rows(results: Sequence[CheckResult]) -> list[tuple[str, ...]]:
    """What :func:`summary_rows` reads back from a report of ``results``."""
    return [(r.name, r.reference.replace("\n", " "), r.tolerance.replace("\n", " "), r.verdict) for r in results]


def _machine() -> str:
    try:
        cores = len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        cores = os.cpu_count() or 1
    return f"{cores} core(s), {platform.machine()}, Python {platform.python_version()}"


def draw(figure: Figure, path: Path) -> Path:
    """``figure`` as a PNG at ``path`` (needs matplotlib)."""

    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    for s in figure.series:
        ax.plot(s.x, s.y, s.style, label=s.label, lw=1.2, ms=4)
    if figure.logx:
        ax.set_xscale("log")
    if figure.logy:
        ax.set_yscale("log")
    ax.set(title=figure.title, xlabel=figure.xlabel, ylabel=figure.ylabel)
    ax.grid(True, which="both", alpha=0.3)
    if len(figure.series) > 1:
        ax.legend()
    fig.tight_layout()
    with written_whole(path) as partial:
        fig.savefig(partial, dpi=DPI)
    plt.close(fig)
    return path


def write_report(results: Sequence[CheckResult], out_dir: str | os.PathLike, wall: float,
                 plots: bool = True) -> tuple[list[Path], bool]:
    """Write ``report.md`` (and the PNG figures when ``plots`` and matplotlib is installed) into
    ``out_dir``; returns the paths written and whether the figures were drawn."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    drawn = False
    images: dict[tuple[str, str], str] = {}
    paths: list[Path] = []
    if plots and any(r.figures for r in results):
        try:
            for r in results:
                for f in r.figures:
                    name = f"{r.name}_{f.stem}.png"
                    paths.append(draw(f, out / name))
                    images[(r.name, f.stem)] = name
            drawn = True
        except ImportError as err:
            if (err.name or "").partition(".")[0] != "matplotlib":
                raise
    failed = [r for r in results if not r.passed]
    lines = [
        TITLE,
        "",
        f"Written by `crane-sim verify` (offshore-crane-sim {__version__}) on {dt.date.today().isoformat()}: "
        f"{len(results)} checks, {len(results) - len(failed)} passed, {len(failed)} failed.",
        f"Wall time: {wall:.1f} s on {_machine()} (the first run on a machine also compiles the model code).",
        "",
        "Each check compares a figure of the model with a result obtained without it: beam theory, a formula, "
        "a balance law, or a second formulation of the same equations. Rerun it with `crane-sim verify --out DIR` "
        "(exit status 0 when every check passes, 1 otherwise); the tests assert the same checks "
        "(`crane_model/apps/verification/`). Showing that a simulation model is credible for its use (DNV-RP-0513, "
        "*Assurance of simulation models*) starts here: each verdict below is computed, with its tolerance and why.",
        "",
    ]
    if failed:
        lines += [f"**Failed:** {', '.join(f'`{r.name}`' for r in failed)}.", ""]
    if plots and not drawn and any(r.figures for r in results):
        lines += [PLOT_EXTRA_NOTE, ""]
    lines += ["## Summary", "", "| " + " | ".join(SUMMARY_HEADER) + " |", "|---|---|---|---|---|"]
    for r in results:
        lines.append(f"| [`{r.name}`](#{_anchor(r)}) | {_cell(r.reference)} | {_cell(r.tolerance)} | "
                     f"{_cell(r.measured)} | {r.verdict} |")
    lines.append("")
    for r in results:
        lines += [f"## {r.title} ({r.name})", "",
                  f"- **Checked:** {r.checked}",
                  f"- **Reference:** {r.reference}",
                  f"- **Tolerance:** {r.tolerance}",
                  f"- **Measured:** {r.measured}",
                  f"- **Verdict:** {r.verdict}",
                  f"- Wall time: {r.wall:.2f} s",
                  ""]
        if r.details:
            lines += [*r.details, ""]
        for f in r.figures:
            if (r.name, f.stem) in images:
                lines += [f"![{f.title}]({images[(r.name, f.stem)]})", ""]
        if r.error:
            lines += ["```", r.error.rstrip(), "```", ""]
    path = out / "report.md"
    with written_whole(path) as partial:
        partial.write_text("\n".join(lines), encoding="utf-8")
    return [path, *paths], drawn
