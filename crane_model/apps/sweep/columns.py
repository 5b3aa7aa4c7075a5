"""The columns of a sweep's tables, each with its type, unit and meaning: the one table that gives
``cases.parquet`` its field metadata (``unit``, ``description``) and docs/sweep.md its column lists
(``python -m crane_model.apps.sweep.report --docs docs/sweep.md`` rewrites them; a test keeps them equal).

A case row (``cases.parquet``, ``cases.csv``) is the grid point (``crane_model.apps.sweep.case``), the lift's
metrics (``crane_model.sea.lift.LiftMetrics``) and the standards' values for the same lift; a cell
row (``operability.csv``) is :func:`crane_model.apps.sweep.operability.operability`'s.  The names are the
contract of issue 22 (docs/sweep.md, "What DIR holds").  Unit ``-``: dimensionless or a label.
"""

from __future__ import annotations

from collections.abc import Mapping

__all__ = ["CASE_COLUMNS", "CELL_COLUMNS", "Column", "field_metadata", "markdown_columns"]


class Column:
    """One column: its Arrow type (``float64``, ``int64``, ``bool``, ``string``), unit and meaning."""

    __slots__ = ("type", "unit", "description")

    def __init__(self, type: str, unit: str, description: str) -> None:
        self.type, self.unit, self.description = type, unit, description


def _table(*entries: tuple[str, str, str, str]) -> dict[str, Column]:
    return {name: Column(type_, unit, description) for name, type_, unit, description in entries}


CASE_COLUMNS: Mapping[str, Column] = _table(
    # the grid point (crane_model.apps.sweep.case.GRID_COLUMNS) and the case's identity
    ("hs", "float64", "m", "significant wave height Hs of the sea state"),
    ("tp", "float64", "s", "peak period Tp of the sea state"),
    ("heading_deg", "float64", "deg", "wave heading"),
    ("load_mass", "float64", "kg", "mass of the load lifted"),
    ("hook_speed", "float64", "m/s", "hoisting speed commanded from hoist_start on"),
    ("seed", "int64", "-", "seed of the sea's realisation (fixes the case's result)"),
    ("key", "string", "-", "the case's key: its file DIR/cases/<key>.parquet"),
    # crane_model.sea.lift.LiftMetrics (its module docstring: the definitions)
    ("hoist_start", "float64", "s", "time the hoist starts"),
    ("rope_taut_time", "float64", "s", "first time at or after hoist_start with a rope force above 0; null: never"),
    ("lift_off_time", "float64", "s", "time the load leaves the deck on a taut rope; null: no lift-off"),
    ("lifted", "bool", "-", "whether the load lifted off within the run"),
    ("peak_eta", "float64", "-", "largest dynamic coefficient eta = S_L / (m_L g) from hoist_start on"),
    ("peak_eta_time", "float64", "s", "time of peak_eta"),
    ("snatch_eta", "float64", "-", "first local maximum of eta from lift-off on; null: no lift-off"),
    ("snatch_time", "float64", "s", "time of snatch_eta; null: no lift-off"),
    ("recontacts", "int64", "-", "number of landings on the deck after lift-off (a count, not a probability)"),
    ("recontacted", "bool", "-", "whether the load landed on the deck again after lift-off"),
    ("max_impact_velocity", "float64", "m/s", "largest closing speed deck minus load at a re-contact; null: none"),
    ("slack_events", "int64", "-", "number of times the rope force fell to 0 after lift-off, load off the deck"),
    ("slacked", "bool", "-", "whether the rope went slack after lift-off with the load off the deck"),
    ("min_tension_fraction", "float64", "-",
     "lowest eta (hoist load / static hook load m g) after lift-off with the load off the deck; null: no lift-off"),
    ("max_offlead_deg", "float64", "deg", "largest absolute offlead of the falls while taut; null: never taut"),
    ("max_sidelead_deg", "float64", "deg", "largest absolute sidelead of the falls while taut; null: never taut"),
    ("liftoff_relative_vz", "float64", "m/s", "vertical velocity of the load minus the deck's at lift-off; null: none"),
    ("liftoff_relative_speed", "float64", "m/s", "speed of the load relative to the deck at lift-off; null: none"),
    # the standards' values for the same lift (crane_model.apps.sweep.case, crane_model.sea.standards)
    ("crane_tip_velocity", "float64", "m/s",
     "V_C: significant vertical velocity of the boom tip from the crane vessel's motion"),
    ("hook_stiffness", "float64", "N/m", "C: vertical stiffness at the hook in the lift-off geometry"),
    ("v_rel_significant", "float64", "m/s",
     "significant vertical velocity of the landing spot relative to the boom tip"),
    ("falls", "int64", "-", "number of falls of the hoist rope (reeving)"),
    ("psi_en13852", "float64", "-", "EN 13852-1 dynamic coefficient psi for this lift"),
    ("dnv_dynamic_factor", "float64", "-", "DNV-ST-0378 dynamic factor for this lift"),
    ("v_hook_required_en13852", "float64", "m/s", "EN 13852-1 minimum hoisting speed V_Hmin; null: none"),
    ("v_hook_required_dnv", "float64", "m/s", "DNV-ST-0378 required hoisting speed; null: the standard gives none"),
    ("v_hook_required_api2c", "float64", "m/s", "API 2C minimum hoisting speed; null: the standard gives none"),
    ("v_hook_required_simulated", "float64", "m/s", "hoisting speed required from v_rel_significant"),
    ("error", "string", "-", "why the case could not run; null: it ran"),
    ("wall_time", "float64", "s", "wall time of the case (the only value a rerun changes)"),
)

# operability.csv: the contract's cell columns, then the verdict's extras.
CELL_COLUMNS: Mapping[str, Column] = _table(
    ("hs", "float64", "m", "significant wave height of the cell"),
    ("tp", "float64", "s", "peak period of the cell"),
    ("heading_deg", "float64", "deg", "wave heading of the cell"),
    ("load_mass", "float64", "kg", "load mass of the cell"),
    ("hook_speed", "float64", "m/s", "hoisting speed of the cell"),
    ("seeds", "int64", "-", "number of seeds (lifts) the cell used"),
    ("eta_mean", "float64", "-", "mean of the per-lift peak eta"),
    ("eta_mpm", "float64", "-", "most probable maximum (Gumbel mode) of the peak eta"),
    ("eta_max", "float64", "-", "largest peak eta of the seeds"),
    ("eta_characteristic", "float64", "-",
     "the characteristic_quantile of the peak eta's Gumbel fit (maximum likelihood)"),
    ("eta_characteristic_upper", "float64", "-",
     "one-sided upper confidence bound of eta_characteristic at confidence (the eta gate's value)"),
    ("p_recontact", "float64", "-", "fraction of the lifts with a re-contact"),
    ("p_recontact_upper", "float64", "-", "Clopper-Pearson upper bound of P(re-contact) at confidence"),
    ("p_slack", "float64", "-", "fraction of the lifts with a slack rope"),
    ("p_slack_upper", "float64", "-", "Clopper-Pearson upper bound of P(slack) at confidence"),
    ("p_low_tension", "float64", "-", "fraction of the lifts with min_tension_fraction below the criterion"),
    ("p_low_tension_upper", "float64", "-", "Clopper-Pearson upper bound of P(low tension) at confidence"),
    ("v_hook_required", "float64", "m/s", "required hoisting speed by [criteria] hook_speed_rule"),
    ("max_offlead_deg", "float64", "deg", "largest absolute offlead over the seeds"),
    ("max_sidelead_deg", "float64", "deg", "largest absolute sidelead over the seeds"),
    ("psi_en13852", "float64", "-", "EN 13852-1 dynamic coefficient psi"),
    ("dnv_dynamic_factor", "float64", "-", "DNV-ST-0378 dynamic factor"),
    ("operable", "bool", "-", "whether every criterion is met (decided at confidence)"),
    ("limiting", "string", "-", "the first failing letter; empty when operable"),
    ("failed", "string", "-", "every failing letter"),
    ("undecided", "string", "-", "every letter the seeds could not decide"),
    ("decided", "bool", "-", "whether every criterion is decided at confidence"),
    ("eta_characteristic_lower", "float64", "-", "one-sided lower confidence bound of eta_characteristic"),
    ("eta_limit", "float64", "-", "the eta limit design_dynamic_coefficient / alpha"),
    ("utilisation", "float64", "-", "eta_characteristic_upper / eta_limit"),
    ("eta_gumbel_beta", "float64", "-", "scale beta of the Gumbel fit of the peak eta"),
    ("n_eta", "int64", "-", "number of lifts with a peak eta (the fit's sample size)"),
    *((f"n_{event}", "int64", "-", f"number of lifts with {meaning}") for event, meaning in (
        ("recontact", "a re-contact"), ("slack", "a slack rope"), ("low_tension", "low tension"),
        ("slack_or_low_tension", "a slack rope or low tension (the S criterion)"),
        ("offlead", "offlead above max_offlead_deg"), ("sidelead", "sidelead above max_sidelead_deg"))),
    *((f"n_{event}_lifts", "int64", "-", f"number of lifts that carry the {event.replace('_', ' ')} value")
      for event in ("recontact", "slack", "low_tension")),
    *((f"p_{event}_lower", "float64", "-", f"Clopper-Pearson lower bound of P({event.replace('_', ' ')}) at "
       "confidence") for event in ("recontact", "slack", "low_tension", "slack_or_low_tension", "offlead",
                                   "sidelead")),
    ("p_slack_or_low_tension", "float64", "-", "fraction of the lifts with a slack rope or low tension"),
    ("p_slack_or_low_tension_upper", "float64", "-",
     "Clopper-Pearson upper bound of P(slack or low tension) at confidence (the S gate's value)"),
    ("p_offlead", "float64", "-", "fraction of the lifts with offlead above max_offlead_deg"),
    ("p_offlead_upper", "float64", "-", "Clopper-Pearson upper bound of P(offlead event) at confidence"),
    ("p_sidelead", "float64", "-", "fraction of the lifts with sidelead above max_sidelead_deg"),
    ("p_sidelead_upper", "float64", "-", "Clopper-Pearson upper bound of P(sidelead event) at confidence"),
)


def field_metadata(name: str, columns: Mapping[str, Column] | None = None) -> dict[bytes, bytes]:
    """The Parquet field metadata (``unit``, ``description``) of column ``name`` of ``columns``
    (default :data:`CASE_COLUMNS`)."""
    column = (CASE_COLUMNS if columns is None else columns).get(name)
    if column is None:  # a column nobody described: say so in the file rather than leave it bare
        return {b"unit": b"", b"description": b"not described in crane_model.apps.sweep.columns"}
    return {b"unit": column.unit.encode(), b"description": column.description.encode()}


def markdown_columns(columns: Mapping[str, Column]) -> str:
    """A markdown table of ``columns``: name, type, unit, meaning."""
    lines = ["| column | type | unit | meaning |", "|---|---|---|---|"]
    lines += [f"| `{name}` | {c.type} | {c.unit} | {c.description} |" for name, c in columns.items()]
    return "\n".join(lines) + "\n"
