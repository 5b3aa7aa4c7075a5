"""One case of a sweep: a lift from the supply vessel's deck in one realisation of one sea state.

``run_case(case) -> dict`` is what a Dask worker runs; it depends only on the case's values (the seed
fixes the sea), so a case rerun anywhere gives the same row bit for bit (but ``wall_time``).
"""

from __future__ import annotations

import dataclasses
import functools
import time
from typing import Any

import numpy as np

import crane_model
from crane_model.api.build import model_for
from crane_model.api.spec import load_spec
from crane_model.errors import CraneError
from crane_model.kernels.layout import Par

from ...sea import standards
from ...sea.geometry import deck_height, to_frame0
from ...sea.lift import run_lift
from ...sea.standards import hook_stiffness
from ...sea.vessel import load_raos, point_motion, vessel_response
from ...sea.waves import Sea, realise
from .sweep_file import Case, SweepFileError, Vessel, _reference_xy, case_key

GRID_COLUMNS = ("hs", "tp", "heading_deg", "load_mass", "hook_speed", "seed")


@functools.lru_cache(maxsize=16)
def _raos(source: str) -> Any:
    """A vessel's RAOs, read once per worker process (the tables take ~40 ms to parse)."""

    return load_raos(source)


def _vessel_motion(vessel: Vessel, waves: Any, point: Any = None) -> np.ndarray:
    """The motion coefficients (N, 6, 2) of ``point`` (vessel axes; default the vessel's own ``point``)."""

    raos = _raos(vessel.raos)
    return vessel_response(raos, waves, vessel.point if point is None else point, location=vessel.location,
                           vessel_heading=np.deg2rad(vessel.heading_deg))


def run_case(case: Case) -> dict[str, Any]:
    """The row of one case: its grid values, its key, every LiftMetrics field, the standards' figures and the
    wall time (s).  A lift the simulator cannot start or finish (no static state, a diverging run) is a row
    with its ``error``, which the operability table marks; ``error`` is None otherwise.

    The standards' inputs (docs: crane_model.sea.standards):

    * ``crane_tip_velocity`` V_C: the significant (2 sigma) vertical velocity of the BOOM TIP from the crane
      vessel's motion, rotations included: the boom head's position relative to the pedestal foot at the
      lift's initial geometry (the still-water crane holding the load at its initial boom angle, slew 0),
      rotated into crane-vessel axes and added to the pedestal foot's ``point``, moved by
      ``vessel_response``'s linearised lever arm (translation + rotation x lever);
    * ``hook_stiffness`` C: at the lift-off geometry, the hook at the deck (hanging length = boom head down
      to the deck of the lift, less LIFT_OFF_CLEARANCE), :func:`_lift_geometry`;
    * the deck of the lift at ``geometry.deck_height`` (landing spot z - pedestal foot z) in the model, in
      place of the crane spec's ``[deck] height``;
    * ``v_rel_significant``: the significant vertical velocity of the landing spot relative to the boom tip,
      2 sqrt(sum_i omega_i^2 |z_deck,i - z_tip,i|^2 / 2) over the same wave components (the relative motion's
      variance, which counts the two vessels' correlation; not the sum of their variances);
    * ``v_hook_required_simulated`` = K_H v_rel_significant: EN 13852-1's V_Hmin = K_H sqrt(V_D^2 + V_C^2)
      with the simulated relative velocity in place of the standard's combination of deck and crane-tip
      velocities (K_H by the reeving's ``falls``, Table B.4);
    * ``v_hook_required_en13852`` (K_H sqrt(V_D^2 + V_C^2) with the boom tip's V_C),
      ``v_hook_required_api2c`` (API Spec 2C 5.4.5.2), ``v_hook_required_dnv`` (None: DNV-ST-0378's minimum
      hoisting speed was not found, standards module docstring).
    """


    start = time.perf_counter()
    row: dict[str, Any] = {name: getattr(case, name) for name in GRID_COLUMNS}
    row["key"] = case_key(case)
    try:
        sea = Sea(hs=case.hs, tp=case.tp, heading=np.deg2rad(case.heading_deg), spectrum=case.spectrum,
                  gamma=case.gamma, spreading_s=case.spreading_s)
        waves = realise(sea, case.duration, case.n_components, case.seed)
        deck = deck_height(case.crane_vessel, case.supply_vessel)
        geometry = _lift_geometry(case.spec, case.discretization, case.load_mass, deck)
        base_response = _vessel_motion(case.crane_vessel, waves)
        deck_response = _vessel_motion(case.supply_vessel, waves)
        tip_response = _vessel_motion(case.crane_vessel, waves, point=_tip_point(case.crane_vessel, geometry.head))
        still = model_for(_spec_with_deck(case.spec, deck), case.discretization)
        model = crane_model.with_sea(still, waves.omega, waves.phase, base_response, deck_response)
        sim = crane_model.Simulator(model, load_start="deck", base_motion="none", hoist_drive="torque",
                                    load_mass=case.load_mass, internal_step=0.0)

        def deck_velocity(t: float) -> np.ndarray:
            return point_motion(deck_response, waves, t)[1][:3]

        _, metrics = run_lift(sim, hoist_start=case.hoist_start, hook_speed=case.hook_speed,
                              duration=case.duration, output_step=case.output_step, deck_velocity=deck_velocity)
        row.update({name: _plain(value) for name, value in dataclasses.asdict(metrics).items()})
        crane_tip = significant_velocity(tip_response[:, 2], waves.omega)
        relative = relative_significant_velocity(deck_response, tip_response, waves.omega)
        falls = geometry.falls
        en = standards.en13852_coefficients(case.hs, case.hook_speed, geometry.stiffness, case.load_mass, crane_tip,
                                            falls=falls)
        dnv = standards.dnv_coefficients(case.hs, case.hook_speed, geometry.stiffness, case.load_mass, crane_tip)
        k_h = standards.K_H[standards.falls_class(falls), "rated"]
        row.update(hook_stiffness=float(geometry.stiffness), crane_tip_velocity=crane_tip, v_rel_significant=relative,
                   falls=falls, psi_en13852=en.dynamic_coefficient, dnv_dynamic_factor=dnv.dynamic_coefficient,
                   v_hook_required_en13852=en.min_hoist_speed, v_hook_required_dnv=dnv.min_hoist_speed,
                   v_hook_required_api2c=standards.api2c_min_hoisting_speed(case.hs),
                   v_hook_required_simulated=k_h * relative, error=None)
    except CraneError as err:
        row["error"] = f"{type(err).__name__}: {err}"[:500]
    row["wall_time"] = time.perf_counter() - start
    return row


@functools.lru_cache(maxsize=8)
def _spec(path: str | None):

    return load_spec(path or None)


@functools.lru_cache(maxsize=16)
def _spec_with_deck(path: str | None, deck: float):
    """The crane spec with its [deck] height at ``deck`` (m in {0}: from the vessels' geometry, replacing the
    spec's own); model_for keys its compiled models by the spec's digest, which the height is part of."""
    spec = _spec(path)
    return dataclasses.replace(spec, deck=dataclasses.replace(spec.deck, height=float(deck)))


@dataclasses.dataclass(frozen=True)
class LiftGeometry:
    """The still-water crane at the start of a lift: ``head`` the boom head in {0} (m, relative to the
    pedestal foot), ``stiffness`` C (N/m) at lift-off, ``hanging_length`` (m) it was taken at, ``falls``."""

    head: tuple[float, float, float]
    stiffness: float
    hanging_length: float
    falls: int


# m: C is taken with the hook this far above the deck.  At the deck itself the heavier load of
# hook_stiffness's finite difference would rest on the deck's contact spring (1e7 N/m, in parallel) and its
# longer-fall state would hang inside the deck, which the statics refuse; C changes by about 0.03 % per m of
# hanging length here (4.250e5 N/m at 88.4 m, 4.237e5 at 89.3 m for the reference crane, K1W1J1)
LIFT_OFF_CLEARANCE = 0.5


@functools.lru_cache(maxsize=64)
def _lift_geometry(spec_path: str | None, discretization: str, load_mass: float, deck: float) -> LiftGeometry:
    """The boom head and C of EN 13852-1 at the lift-off geometry, once per worker process and (spec,
    discretization, load mass, deck height): the still-water crane with the load hanging (at the simulator's
    default hanging length) gives the loaded boom head; C is standards.hook_stiffness (four static states)
    with the hook at the deck, i.e. the hanging length from that head down to the deck height ``deck``,
    less LIFT_OFF_CLEARANCE: the geometry of the load as it leaves the deck.  (The statics hold the boom
    angle, so the loaded head is where it is at any hanging length.)"""


    model = model_for(_spec_with_deck(spec_path, deck), discretization)
    sim = crane_model.Simulator(model, load_start="hanging", base_motion="none", hoist_drive="torque",
                                load_mass=load_mass)
    out = sim.outputs()
    head = (float(out["boom_head_x"]), float(out["boom_head_y"]), float(out["boom_head_z"]))
    length = head[2] - float(deck) - LIFT_OFF_CLEARANCE
    stiffness = hook_stiffness(sim, hanging_length=length)
    return LiftGeometry(head, stiffness, length, int(round(float(model.kernel.par[Par.REEVING]))))


LANDING_TOLERANCE = 1.0  # m: the landing spot may sit this far (horizontally) from under the boom head


def check_lift_geometry(sweep: Any) -> None:
    """Refuse a sweep whose lift cannot start where its vessels put it, before any case runs: for each load
    mass the crane (its spec, discretization) must reach the deck of the lift (geometry.deck_height) with
    the load resting on it (the simulator's start checks the rope paid out and the two-block clearance),
    and the landing spot must lie under the boom head at slew 0 within LANDING_TOLERANCE (the model puts
    the deck's contact under the head; the deck's motion is the landing spot's).  Raises
    sweep_file.SweepFileError listing the problems."""


    deck = deck_height(sweep.crane_vessel, sweep.supply_vessel)
    model = model_for(_spec_with_deck(sweep.spec, deck), sweep.discretization)
    problems = []
    for mass in sweep.load_mass:
        try:
            out = crane_model.Simulator(model, load_start="deck", base_motion="none", hoist_drive="torque",
                                        load_mass=mass, internal_step=0.0).outputs()
        except CraneError as err:
            problems.append(f"`supply_vessel.point`: the crane cannot start the lift of {mass:g} kg from the deck at "
                            f"{deck:g} m in the crane frame (supply_vessel.point z - crane_vessel.point z), got "
                            f"{list(sweep.supply_vessel.point)}; expected a deck the hook reaches ({err})")
            continue
        landing = to_frame0(sweep.supply_vessel, sweep.supply_vessel.point[:2], _reference_xy(sweep.supply_vessel))
        head = (out["boom_head_x"], out["boom_head_y"])
        off = float(np.hypot(landing[0] - head[0], landing[1] - head[1]))
        if off > LANDING_TOLERANCE:
            problems.append(f"`supply_vessel.location`: the landing spot is {off:.3g} m from under the boom head, got "
                            f"the spot at ({landing[0]:.4g}, {landing[1]:.4g}) m in the crane frame; expected within "
                            f"{LANDING_TOLERANCE:g} m of the boom head at ({head[0]:.4g}, {head[1]:.4g}) m")
            break
    if problems:
        raise SweepFileError(problems, sweep.path)


def _tip_point(crane_vessel: Vessel, head: tuple[float, float, float]) -> tuple[float, float, float]:
    """The boom tip in crane-vessel axes: the pedestal foot's ``point`` plus the head's offset from the foot
    in {0}, turned from {0}'s axes into the vessel's (by -heading)."""
    psi = np.deg2rad(crane_vessel.heading_deg)
    c, s = np.cos(psi), np.sin(psi)
    dx, dy, dz = head
    return (crane_vessel.point[0] + c * dx + s * dy, crane_vessel.point[1] - s * dx + c * dy,
            crane_vessel.point[2] + dz)


def significant_velocity(coefficients: np.ndarray, omega: np.ndarray) -> float:
    """2 sigma of the velocity of a motion sum_i A_i sin + B_i cos (coefficients (N, 2)): the significant
    velocity amplitude, as Hs = 4 sigma is the significant wave height; sigma^2 = sum_i omega_i^2
    (A_i^2 + B_i^2) / 2 (the components' phases are independent and uniform)."""
    variance = 0.5 * np.sum((omega**2) * (coefficients[:, 0] ** 2 + coefficients[:, 1] ** 2))
    return float(2.0 * np.sqrt(variance))


def relative_significant_velocity(landing: np.ndarray, tip: np.ndarray, omega: np.ndarray) -> float:
    """The significant vertical velocity (m/s) of the landing spot relative to the boom tip, from their
    motion coefficients (N, 6, 2) on the same wave components: the variance of the difference, so motions
    in phase cancel and motions in antiphase add (not the sum of the two variances)."""
    return significant_velocity(landing[:, 2] - tip[:, 2], omega)


def _plain(value: Any) -> Any:
    """A LiftMetrics value as a Parquet-friendly scalar (None stays None: a Parquet null, not NaN)."""
    if value is None:
        return None
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    return float(value)
