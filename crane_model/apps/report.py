"""Results on disk: the CSV writer, the plots of the paper's Figs. 7-8 and the signal table in Markdown.

Every column name, unit and description comes from the signal table
(:mod:`crane_model.signals`); nothing here knows a signal the table does not.

``history`` is what :func:`crane_model.run_scenario` returns: ``{"time": array,
<output name>: array, ...}``, all of the same length.
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterable, Mapping
from importlib.resources import files
from pathlib import Path
from typing import Any

import numpy as np

from ..api.files import written_whole
from ..api.run_record import RunRecord, read_record, record_fields
from ..api.spec import RULES, _default_data
from ..errors import InputError
from ..signals import BY_NAME, OUTPUT_NAMES, Signal

__all__ = ["CSV_COLUMNS", "PLOTS", "RUN_KEY", "csv_metadata_path", "plot_history", "read_csv_record",
           "signal_table_markdown", "spec_keys_markdown", "write_csv", "write_csv_metadata"]

CSV_COLUMNS: tuple[str, ...] = ("time", *OUTPUT_NAMES)
RUN_KEY = "crane_sim:run"  # the sidecar's key of the run record (a CSVW processor ignores it: a prefixed name)

# One PNG per entry: (file stem, output name, axis label, scale factor applied to the values).
PLOTS: tuple[tuple[str, str, str, float], ...] = (
    ("load_z", "load_z", "load z [m]", 1.0),
    ("load_az", "load_az", r"load $\ddot{z}$ [m/s$^2$]", 1.0),
    ("hoist_rope_force", "hoist_rope_force", "hoist rope force $S_L$ [kN]", 1e-3),
    ("dynamic_coefficient", "dynamic_coefficient", r"dynamic coefficient $\eta$ [-]", 1.0),
)
DPI = 150


def _columns(history: Mapping[str, np.ndarray], names: Iterable[str]) -> list[np.ndarray]:
    missing = [name for name in names if name not in history]
    if missing:
        raise KeyError(f"history lacks the column(s) {', '.join(missing)}; expected time and every output")
    cols = [np.asarray(history[name], dtype=float).ravel() for name in names]
    lengths = {len(c) for c in cols}
    if len(lengths) != 1:
        raise ValueError(f"history columns differ in length: {sorted(lengths)}")
    return cols


def write_csv(history: Mapping[str, np.ndarray], path: str | os.PathLike, record: RunRecord | None = None) -> Path:
    """Write ``history`` as CSV: header ``time`` then the outputs in signal-table order, values ``%.10g``;
    the units and meanings go into the sidecar ``<file>-metadata.json`` (:func:`write_csv_metadata`),
    and so does the run's ``record`` when given, under ``RUN_KEY`` (:func:`read_csv_record` reads it)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    data = np.column_stack(_columns(history, CSV_COLUMNS))
    with written_whole(path) as partial:
        np.savetxt(partial, data, fmt="%.10g", delimiter=",", header=",".join(CSV_COLUMNS), comments="")
    columns = [("time", "s", "simulation time")]
    columns += [(name, BY_NAME[name].unit, BY_NAME[name].description
                 + (" (1 = true, 0 = false)" if BY_NAME[name].kind == "bool" else "")) for name in OUTPUT_NAMES]
    extra = None
    if record is not None:  # record_fields' JSON texts, stored as JSON values: the sidecar stays readable
        extra = {RUN_KEY: {key: json.loads(text) for key, text in record_fields(record).items()}}
    write_csv_metadata(path, columns, "time history of the outputs, one row per output step", extra)
    return path


def read_csv_record(path: str | os.PathLike) -> RunRecord:
    """The run record in the sidecar of the CSV file ``path`` (written by :func:`write_csv`); raises
    InputError naming the sidecar and what is wrong (no record, or the record's bad keys)."""
    target = csv_metadata_path(path)
    try:
        meta = json.loads(target.read_text(encoding="utf-8"))
    except OSError as exc:
        raise InputError(f"`{target}`: cannot be read, got {exc.strerror or exc}; expected the sidecar of "
                         f"{Path(path).name} (write_csv)") from exc
    except ValueError as exc:
        raise InputError(f"`{target}`: not JSON, got {exc}; expected a CSVW sidecar") from exc
    fields = meta.get(RUN_KEY) if isinstance(meta, dict) else None
    if not isinstance(fields, dict):
        raise InputError(f"`{target}`: no run record, got {'no' if fields is None else 'a bad'} `{RUN_KEY}`; "
                         f"expected a table of the run record's keys (write_csv with a record)")
    return read_record({key: json.dumps(value) for key, value in fields.items()}, f"`{target}` `{RUN_KEY}`")


def csv_metadata_path(path: str | os.PathLike) -> Path:
    """Where the units of a CSV file are: ``results.csv`` -> ``results.csv-metadata.json``."""
    return Path(f"{path}-metadata.json")


def write_csv_metadata(path: str | os.PathLike, columns: Iterable[tuple[str, str, str]], title: str,
                       extra: Mapping[str, Any] | None = None) -> Path:
    """The units of a CSV file in a W3C "CSV on the Web" sidecar (``csv_metadata_path``).

    ``columns``: ``(name, unit, description)`` in file order; unit "1" is dimensionless and ""
    a label.  The CSV keeps one plain header row of names, so numpy, pandas, FMPy and
    spreadsheets read it as numbers, and names stay the ones the signal table gives; CSVW
    processors find the sidecar by its name, and people and scripts read it as JSON.  ``extra``
    adds top-level keys (``RUN_KEY``: the run record).
    """
    path = Path(path)
    meta = {
        "@context": "http://www.w3.org/ns/csvw",
        "url": path.name,
        "dc:title": title,
        "tableSchema": {"columns": [
            {"name": name, "titles": name, "datatype": "number" if unit else "string",
             "dc:description": description, **({"schema:unitText": unit} if unit else {})}
            for name, unit, description in columns
        ]},
        **(extra or {}),
    }
    target = csv_metadata_path(path)
    with written_whole(target) as partial:
        partial.write_text(json.dumps(meta, indent=1) + "\n", encoding="utf-8")
    return target


def _pyplot():
    import matplotlib  # the `plot` extra: `crane-sim run` writes its CSV without it

    matplotlib.use("Agg")  # files only, never a display
    import matplotlib.pyplot as plt  # the `plot` extra, after the back end is chosen

    return plt


def _draw(ax, histories: Mapping[str, Mapping[str, np.ndarray]], name: str, label: str, scale: float) -> None:
    for case, hist in histories.items():
        time, values = _columns(hist, ("time", name))
        ax.plot(time, values * scale, label=case, linewidth=1.2)
    ax.set_ylabel(label)
    ax.grid(True, alpha=0.4)


def _legend(ax, histories: Mapping) -> None:
    if histories:
        ax.legend(loc="best", fontsize="small")


def plot_history(
    histories: Mapping[str, Mapping[str, np.ndarray]], out_dir: str | os.PathLike, prefix: str = ""
) -> list[Path]:
    """Plot one or more runs like the paper's Figs. 7-8; returns the written PNG paths.

    ``histories`` maps a label (a case name such as ``K3W3J3``) to a history.
    Writes ``<prefix>load_z.png``, ``<prefix>load_az.png``, ``<prefix>hoist_rope_force.png``,
    ``<prefix>dynamic_coefficient.png`` and ``<prefix>overview.png`` (the four panels
    stacked over a shared time axis) into ``out_dir``, at 150 dpi.
    """
    plt = _pyplot()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []

    for stem, name, label, scale in PLOTS:
        fig, ax = plt.subplots(figsize=(8.0, 4.5), layout="constrained")
        _draw(ax, histories, name, label, scale)
        ax.set_xlabel("time [s]")
        ax.set_title(BY_NAME[name].description, fontsize="medium")
        _legend(ax, histories)
        path = out / f"{prefix}{stem}.png"
        with written_whole(path) as partial:
            fig.savefig(partial, dpi=DPI)
        plt.close(fig)
        written.append(path)

    fig, axes = plt.subplots(len(PLOTS), 1, figsize=(8.0, 10.0), sharex=True, layout="constrained")
    for ax, (_stem, name, label, scale) in zip(axes, PLOTS, strict=True):
        _draw(ax, histories, name, label, scale)
    axes[-1].set_xlabel("time [s]")
    _legend(axes[0], histories)
    fig.suptitle("load z, its second derivative, hoist rope force and dynamic coefficient")
    path = out / f"{prefix}overview.png"
    with written_whole(path) as partial:
        fig.savefig(partial, dpi=DPI)
    plt.close(fig)
    written.append(path)
    return written


def _cell(text: str) -> str:
    return text.replace("|", r"\|")


def signal_table_markdown(signals: Iterable[Signal], *, details: bool = False) -> str:
    """A Markdown table (name, unit, meaning) of ``signals``, e.g. ``signals.OUTPUTS``; with
    ``details`` also each one's default and allowed values (for inputs and parameters).

    The README's outputs table and the tables of ``docs/interfaces.md`` are this function's
    output pasted in; tests keep them equal.
    """
    if details:
        lines = ["| name | unit | default | allowed | meaning |", "|---|---|---|---|---|"]
    else:
        lines = ["| name | unit | meaning |", "|---|---|---|"]
    for sig in signals:
        unit = "bool" if sig.kind == "bool" else (sig.unit or "-")
        if details:
            default = f'"{sig.default}"' if sig.kind == "string" else f"{sig.default:g}"
            lines.append(f"| `{sig.name}` | {_cell(unit)} | `{_cell(default)}` | {_cell(sig.expected())} "
                         f"| {_cell(sig.description)} |")
        else:
            lines.append(f"| `{sig.name}` | {_cell(unit)} | {_cell(sig.description)} |")
    return "\n".join(lines) + "\n"


def _reference_comments() -> dict[tuple[str, str], str]:
    """``(section, key) -> comment`` of the built-in reference TOML (its unit and meaning)."""

    text = (files(__package__.rpartition(".")[0]) / "data" / "reference_crane.toml").read_text(encoding="utf-8")
    comments: dict[tuple[str, str], str] = {}
    section = ""
    for line in text.splitlines():
        stripped = line.strip()
        if stripped.startswith("[") and not stripped.startswith("[["):
            section = stripped[1 : stripped.index("]")]
        elif "=" in stripped and not stripped.startswith("#"):
            key, _, rest = stripped.partition("=")
            comments[(section, key.strip())] = rest.partition("#")[2].strip()
    return comments


LIST_MEANINGS = {  # the list keys, whose reference TOML comment stands above them
    "harmonics": "each row adds amplitude sin(omega t + phase) to one degree of freedom: m or rad, rad/s, rad",
    "fem_table": "rows [M_k (N m), dU_y (m), dU_z (m)] of section 4.1, Table 1",
}


def _toml_number(value) -> str:
    if isinstance(value, list):
        return "[" + ", ".join(_toml_number(v) for v in value) + "]"
    return f"{value:.6g}" if isinstance(value, float) else repr(value)


def spec_keys_markdown() -> str:
    """Every key of a crane spec as Markdown tables, one per section: the reference crane's value,
    its unit and meaning (the reference TOML's comment) and the allowed values (``spec.RULES``).
    ``docs/spec-format.md`` holds this output; a test keeps them equal."""

    data = _default_data()
    comments = _reference_comments()
    out = []
    for section, rules in RULES.items():
        out += [f"### `[{section}]`", "", "| key | reference crane | unit, meaning | allowed |", "|---|---|---|---|"]
        for key, rule in rules.items():
            value = data[section][key]
            if rule.kind in ("harmonics", "fem_table"):
                shown = f"{len(value)} rows" if value else "none"
            else:
                shown = f"`{_toml_number(value)}`"
            meaning = comments.get((section, key), "") or LIST_MEANINGS.get(key, "")
            out.append(f"| `{key}` | {_cell(shown)} | {_cell(meaning) or '-'} | {_cell(rule.expected)} |")
        out.append("")
    return "\n".join(out)
