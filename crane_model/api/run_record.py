"""The run record: what repeats a run, written once and read back through one pair of functions.

A :class:`RunRecord` holds the crane spec (its canonical data and digest), the flat parameters (the
signal table's names, model parameters included), the package version, where the run came from,
the time grid and the commands applied.  :func:`record_fields` turns it into ``{key: JSON text}``
(what an MCAP metadata record or the CSV's sidecar holds) and :func:`read_record` turns such fields
back into a record, checking every key, so the MCAP log of ``crane-sim run`` and of the ROS node, the
CSV's sidecar and replay share one format.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from .._version import __version__
from ..errors import InputError
from ..signals import INPUT_NAMES, PARAMETER_NAMES
from .build import spec_digest
from .spec import spec_to_dict

__all__ = ["RunRecord", "make_record", "read_record", "record_fields"]

Command = tuple[float, dict[str, float]]


@dataclass(frozen=True)
class RunRecord:
    """What a run was: enough to run it again.

    ``parameters`` are flat signal-table names (``discretization`` and ``pedestal_model`` included;
    the crane itself is ``spec``, the canonical data of ``spec_to_dict``, with its ``spec_digest``).
    ``commands`` are ``(time, {input: value})`` changes in the order applied; ``output_step`` is the
    recording step (None: as the node's updates came); ``planned_t_end`` the end the run aimed at."""

    source: str
    spec: dict[str, Any]
    spec_digest: str
    parameters: dict[str, Any]
    version: str
    t_start: float = 0.0
    planned_t_end: float | None = None
    output_step: float | None = None
    commands: tuple[Command, ...] = ()
    scenario: str | None = None
    extra: dict[str, Any] = field(default_factory=dict)  # what a source adds (the node's resets, ...)

    @property
    def discretization(self) -> str:
        return str(self.parameters.get("discretization", ""))

    @property
    def pedestal_model(self) -> str:
        return str(self.parameters.get("pedestal_model", "rfem"))


def make_record(source: str, sim: Any, parameters: Mapping[str, Any], *, t_start: float = 0.0,
                planned_t_end: float | None = None, output_step: float | None = None,
                commands: tuple[Command, ...] | list[Command] = (), scenario: str | None = None,
                **extra: Any) -> RunRecord:
    """The record of a run of simulator ``sim`` built from the flat ``parameters``: the model's
    parameters are taken from the model itself (the values it was compiled with), the RK4 step from
    the simulator (the one it chose when ``internal_step`` was 0)."""

    model = sim.model
    params = {name: value for name, value in parameters.items() if name != "spec_file"}
    params.update(discretization=model.discretization.name, pedestal_model=model.pedestal_model,
                  internal_step=sim.internal_step)
    return RunRecord(source=source, spec=spec_to_dict(model.spec), spec_digest=spec_digest(model.spec),
                     parameters=params, version=__version__, t_start=float(t_start),
                     planned_t_end=None if planned_t_end is None else float(planned_t_end),
                     output_step=None if output_step is None else float(output_step),
                     commands=tuple((float(t), dict(v)) for t, v in commands), scenario=scenario, extra=dict(extra))


_FIELDS = ("source", "spec", "spec_digest", "parameters", "version", "t_start", "planned_t_end", "output_step",
           "commands", "scenario")


def record_fields(record: RunRecord) -> dict[str, str]:
    """``{key: JSON text}`` of a record (``extra`` keys at the top level too)."""
    fields = {name: getattr(record, name) for name in _FIELDS}
    fields["commands"] = [[t, v] for t, v in record.commands]
    fields.update(record.extra)
    return {key: json.dumps(value, allow_nan=False) for key, value in fields.items()}


def _finite(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def read_record(fields: Mapping[str, Any], where: str = "the run record") -> RunRecord:
    """The record of ``fields`` (JSON texts as :func:`record_fields` writes them, or values already
    decoded); raises InputError naming the key of every problem found."""
    values: dict[str, Any] = {}
    problems: list[str] = []
    for key, text in fields.items():
        if isinstance(text, str) and key not in ("source", "spec_digest", "version", "scenario"):
            try:
                values[key] = json.loads(text)
            except ValueError:
                problems.append(f"`{key}`: not JSON, got {text[:60]!r}")
        elif isinstance(text, str):
            try:
                values[key] = json.loads(text)
            except ValueError:
                values[key] = text  # written by hand without quotes
        else:
            values[key] = text
    missing = [key for key in ("spec", "parameters") if key not in values]
    if missing:
        problems.append(f"lacks {', '.join(f'`{k}`' for k in missing)}")
    if problems:
        raise InputError(f"{where}: " + "; ".join(problems))
    if not isinstance(values["spec"], dict):
        problems.append(f"`spec`: not a table, got {str(values['spec'])[:60]!r}")
    params = values["parameters"]
    if not isinstance(params, dict):
        problems.append(f"`parameters`: not a table, got {str(params)[:60]!r}")
        params = {}
    for name, value in params.items():
        if name not in PARAMETER_NAMES:
            problems.append(f"`parameters.{name}`: unknown parameter, got {str(value)[:60]!r}; expected one of: "
                            f"{', '.join(PARAMETER_NAMES)}")
        elif not (isinstance(value, str) or _finite(value)):
            problems.append(f"`parameters.{name}`: not a number or a string, got {str(value)[:60]!r}")
    for key in ("t_start", "planned_t_end", "output_step"):
        value = values.get(key)
        if value is not None and not _finite(value):
            problems.append(f"`{key}`: not a finite number, got {str(value)[:60]!r}")
    commands = []
    raw = values.get("commands", [])
    if not isinstance(raw, list):
        problems.append(f"`commands`: not a list, got {str(raw)[:60]!r}")
        raw = []
    for i, entry in enumerate(raw):
        if not (isinstance(entry, list) and len(entry) == 2 and _finite(entry[0]) and isinstance(entry[1], dict)
                and all(k in INPUT_NAMES and _finite(v) for k, v in entry[1].items())):
            problems.append(f"`commands[{i}]`: not [time, {{input: value}}] with finite numbers and input "
                            f"names, got {str(entry)[:60]!r}")
            continue
        commands.append((float(entry[0]), dict(entry[1])))
    for key in ("source", "spec_digest", "version"):
        if key in values and not isinstance(values[key], str):
            problems.append(f"`{key}`: not a string, got {str(values[key])[:60]!r}")
    if problems:
        raise InputError(f"{where}: " + "; ".join(problems))
    extra = {key: value for key, value in values.items() if key not in _FIELDS}
    return RunRecord(source=values.get("source", ""), spec=values["spec"], spec_digest=values.get("spec_digest", ""),
                     parameters=params, version=values.get("version", ""), t_start=float(values.get("t_start", 0.0)),
                     planned_t_end=values.get("planned_t_end"), output_step=values.get("output_step"),
                     commands=tuple(commands), scenario=values.get("scenario"), extra=extra)
