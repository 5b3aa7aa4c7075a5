"""The dynamic coefficient of a lift off a supply vessel by the design standards' simple formulas, and
their minimum hoisting speeds, to set beside the simulated eta and relative velocity
(``crane_model.sea.lift``, ``crane_model.apps.sweep.case``); and the crane's hook stiffness they need.

All three use the single-degree-of-freedom snatch estimate: a rope system of vertical stiffness ``C``
(N/m) at the hook picking up a weight ``W = m g`` (N) at a relative velocity ``v_R`` (m/s) stretches
until the kinetic energy is stored, so

    psi = 1 + v_R sqrt(C / (g W))        (= 1 + v_R sqrt(C / m) / g)

EN 13852-1:2013 (offshore cranes, general purpose), lifts from a supply vessel, as implemented:

* deck velocity ``V_D = 6.0 Hs / (Hs + 8.0)`` (m/s, ``Hs`` the significant wave height, m; Table B.2,
  the supply-vessel row);
* crane-tip velocity ``V_C``: the vertical velocity of the BOOM TIP from the motion of the vessel the crane
  stands on (Table B.3 gives values for a crane on a floating installation; this project passes the boom
  tip's simulated significant velocity, ``crane_model.apps.sweep.case``); 0 for a bottom-founded platform;
* minimum hoisting speed ``V_Hmin = K_H sqrt(V_D^2 + V_C^2)`` (Annex B) with the velocity factor ``K_H``
  (Table B.4) = 0.50 (single-fall reeving) or 0.28 (multiple falls) at rated capacity, 0.65 / 0.40 with no
  hook load.  ``falls`` is the reeving's number of falls between boom head and hook (``Par.REEVING``; the
  reference crane has 2: multiple, K_H = 0.28);
* relative velocity ``V_R = V_H + sqrt(V_D^2 + V_C^2)`` (``V_H`` the hoisting speed): the hoisting speed
  adds to the deck and crane-tip velocities, which are combined as independent motions.

Sources for EN 13852-1: the standard itself is not freely available.  ``V_D`` (Table B.2), ``V_C``
(Table B.3), ``K_H`` (Table B.4) and ``V_Hmin`` are as quoted with those table numbers by two independent
public sources, C. Kunte's note "Offshore crane" (ckunte.net/2016/crane; github.com/ckunte/m-one,
inc/crane.typ; gist ckunte/4ba581c85bcfd50976ef, "EN13852-1:2013") and a public Python module
implementing EN 13852-1:2013 (``vd``, ``kh``, ``vh``).  The form of ``V_R`` could not be checked against a
public source: it is the form consistent with ``V_Hmin`` (the same ``sqrt(V_D^2 + V_C^2)``), not verified.

DNV-ST-0378 (offshore and platform lifting appliances; formerly DNV Standard for Certification 2.22), as
implemented (:func:`dnv_coefficients`):

* ``v_r = max(0.5 v_L, V_H) + sqrt(v_d^2 + v_c^2)`` with ``v_L`` the hoisting (lifting) speed and
  ``V_H = 0.1 (Hs + 1)`` (m/s, Hs in m): the hoisting term 0.5 v_L is replaced by V_H where that is larger;
* ``psi`` from the snatch formula above, and not less than 1.3;
* ``v_d`` defaults to the EN 13852-1 supply-vessel value above (pass ``deck_velocity`` for another).

Sources for DNV: the form ``v_r = 0.5 v_L + sqrt(v_c^2 + v_d^2)`` with ``psi = 1 + (v_r / g) sqrt(k / m)``
is quoted as the classification-society rule by nodynamics.com ("Crane load chart", knowledge hub), which
also says psi is normally never taken below a floor.  The V_H substitution and the 1.3 floor are from this
project's issue 22 (which attributes them to DNV-ST-0378); NEITHER could be checked against DNV-ST-0378's
own text (not freely available; no public copy of the clause was found), so no clause number is given.
DNV-ST-0378's minimum hoisting speed: none was found in public sources (the V_H above is a term of the
relative velocity, not a required hook speed), so this module gives none and the sweep's
``v_hook_required_dnv`` is null.

API Spec 2C (offshore pedestal-mounted cranes), 7th edition (2012), clause 5.4.5.2 (off-board lifts: "the
hoisting velocity at the elevation where lift is initiated (i.e., supply boat deck level) shall be fast
enough to avoid re-contact after the load is lifted"), minimum steady hoisting velocity in ft/s with the
significant wave height in ft (:func:`api2c_min_hoisting_speed` converts at its boundary, 1 ft = 0.3048 m):

    V_hmin = 0.033 + 0.098 Hsig            Hsig <= 6 ft
    V_hmin = 0.067 (Hsig + 3.3)            Hsig >  6 ft

Source: C. Kunte's note and gist above, quoting API Spec 2C 7th ed. section 5.4.5.2.  The 8th edition
(October 2020) was not available to check; the two branches meet within 0.002 ft/s at 6 ft, as quoted.

None of the standards' other load cases or tables (other vessel types, the offlead/sidelead of B.3) are
applied: these are the formulas alone.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..api.simulate import Simulator
from ..errors import InputError
from ..kernels.layout import Par, Sim

__all__ = ["API2C_EDITION", "DNV_MIN_DYNAMIC_FACTOR", "GRAVITY", "StandardCoefficients", "api2c_min_hoisting_speed",
           "dnv_coefficients", "dnv_hoisting_term", "en13852_coefficients", "falls_class", "hook_stiffness",
           "min_hoisting_speed", "rope_stiffness", "snatch_coefficient", "supply_vessel_deck_velocity"]

GRAVITY = 9.81  # m/s2, the standards' g
K_H = {("single", "rated"): 0.50, ("multiple", "rated"): 0.28, ("single", "none"): 0.65, ("multiple", "none"): 0.40}
DNV_MIN_DYNAMIC_FACTOR = 1.3  # the floor of DNV's psi (issue 22; not checked against DNV-ST-0378's text)
FOOT = 0.3048  # m per ft, exact (API Spec 2C's units)
API2C_EDITION = "API Spec 2C 7th ed. (2012), 5.4.5.2"


@dataclass(frozen=True)
class StandardCoefficients:
    """One standard's figures for one lift (velocities m/s, stiffness N/m, mass kg)."""

    standard: str
    hs: float
    hook_speed: float
    stiffness: float
    hook_load_mass: float
    deck_velocity: float
    crane_tip_velocity: float
    relative_velocity: float
    dynamic_coefficient: float
    min_hoist_speed: float | None  # None where the standard gives no minimum hoisting speed
    hoist_speed_sufficient: bool | None  # hook_speed >= min_hoist_speed (None when that is None)


def _check(name: str, value: float, minimum: float = 0.0, strict: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) \
            or value < minimum or (strict and value == minimum):
        raise InputError(f"`{name}`: got {value!r}; expected a finite number {'>' if strict else '>='} {minimum:g}")
    return float(value)


def falls_class(falls: int | str) -> str:
    """EN 13852-1 Table B.4's reeving class: "single" for 1 fall, "multiple" for 2 or more (a class name
    passes through)."""
    if falls in ("single", "multiple"):
        return str(falls)
    if isinstance(falls, bool) or not isinstance(falls, (int, float)) or falls < 1 or falls != int(falls):
        raise InputError(f"`falls`: got {falls!r}; expected a whole number of falls >= 1, or single / multiple")
    return "single" if int(falls) == 1 else "multiple"


def supply_vessel_deck_velocity(hs: float) -> float:
    """EN 13852-1 Table B.2 deck velocity of a supply vessel, ``V_D = 6.0 Hs / (Hs + 8.0)`` (m/s)."""
    hs = _check("hs", hs)
    return 6.0 * hs / (hs + 8.0)


def min_hoisting_speed(hs: float, crane_tip_velocity: float = 0.0, *, falls: int | str = "single",
                       load: str = "rated") -> float:
    """EN 13852-1 minimum hoisting speed off a supply vessel, ``K_H sqrt(V_D^2 + V_C^2)`` (m/s);
    ``falls`` the number of falls (1: single, 2+: multiple; or the class name), ``load`` "rated"
    (capacity) or "none" (no hook load): K_H from Table B.4."""
    kind = falls_class(falls)
    if (kind, load) not in K_H:
        raise InputError(f"`load`: got {load!r}; expected rated or none")
    vc = _check("crane_tip_velocity", crane_tip_velocity)
    return K_H[kind, load] * math.hypot(supply_vessel_deck_velocity(hs), vc)


def api2c_min_hoisting_speed(hs: float) -> float:
    """API Spec 2C (7th ed., 5.4.5.2) minimum steady hoisting velocity for an off-board lift (m/s), from
    ``hs`` in m: the standard's ft/s formula of Hsig in ft (module docstring), converted at this boundary."""
    hs_ft = _check("hs", hs) / FOOT
    v_ft = 0.033 + 0.098 * hs_ft if hs_ft <= 6.0 else 0.067 * (hs_ft + 3.3)
    return v_ft * FOOT


def snatch_coefficient(relative_velocity: float, stiffness: float, hook_load_mass: float,
                       g: float = GRAVITY) -> float:
    """``psi = 1 + v_R sqrt(C / (g W))`` with ``W = m g``."""
    weight = _check("hook_load_mass", hook_load_mass, strict=True) * g
    return 1.0 + _check("relative_velocity", relative_velocity) * math.sqrt(
        _check("stiffness", stiffness, strict=True) / (g * weight))


def en13852_coefficients(hs: float, hook_speed: float, stiffness: float, hook_load_mass: float,
                         crane_tip_velocity: float = 0.0, *, falls: int | str = "single", g: float = GRAVITY
                         ) -> StandardCoefficients:
    """EN 13852-1 dynamic coefficient of a lift off a supply vessel and its minimum hoisting speed with
    K_H from ``falls`` (module docstring)."""
    vd = supply_vessel_deck_velocity(hs)
    vc = _check("crane_tip_velocity", crane_tip_velocity)
    vh = _check("hook_speed", hook_speed)
    vr = vh + math.hypot(vd, vc)
    vmin = min_hoisting_speed(hs, vc, falls=falls)
    return StandardCoefficients("EN 13852-1:2013", float(hs), vh, float(stiffness), float(hook_load_mass), vd, vc, vr,
                                snatch_coefficient(vr, stiffness, hook_load_mass, g), vmin, vh >= vmin)


def dnv_hoisting_term(hs: float, hook_speed: float) -> float:
    """DNV's hoisting term of the relative velocity: ``max(0.5 v_L, V_H)`` with ``V_H = 0.1 (Hs + 1)`` (m/s)."""
    return max(0.5 * _check("hook_speed", hook_speed), 0.1 * (_check("hs", hs) + 1.0))


def dnv_coefficients(hs: float, hook_speed: float, stiffness: float, hook_load_mass: float,
                     crane_tip_velocity: float = 0.0, *, deck_velocity: float | None = None,
                     g: float = GRAVITY) -> StandardCoefficients:
    """DNV-ST-0378 dynamic factor, ``v_r = max(0.5 v_L, 0.1 (Hs + 1)) + sqrt(v_d^2 + v_c^2)``,
    ``psi = max(1.3, 1 + v_r sqrt(C / (g W)))`` (module docstring: not checked against the standard's text).
    No minimum hoisting speed (``min_hoist_speed`` None)."""
    vd = supply_vessel_deck_velocity(hs) if deck_velocity is None else _check("deck_velocity", deck_velocity)
    vc = _check("crane_tip_velocity", crane_tip_velocity)
    vh = _check("hook_speed", hook_speed)
    vr = dnv_hoisting_term(hs, vh) + math.hypot(vd, vc)
    psi = max(DNV_MIN_DYNAMIC_FACTOR, snatch_coefficient(vr, stiffness, hook_load_mass, g))
    return StandardCoefficients("DNV-ST-0378", float(hs), vh, float(stiffness), float(hook_load_mass), vd, vc, vr,
                                psi, None, None)


def _hanging(sim: Any, mass: float, length: float, boom_angle: float | None = None):

    params = {**sim.params, "load_start": "hanging", "base_motion": "none", "load_mass": mass,
              "hanging_rope_length": length}
    if boom_angle is not None:
        params["initial_boom_angle"] = boom_angle
    s = Simulator(sim.model, **params)
    ropes = np.array([s.data.sim[Sim.HOIST_L0], s.data.sim[Sim.LUFF_L0]], dtype=float)
    return ropes, float(s.outputs()["load_z"]), s


def hook_stiffness(sim: Any, *, hanging_length: float | None = None, relative_mass_step: float = 0.01,
                   length_step: float = 0.05, angle_step: float = 1e-3) -> float:
    """The vertical stiffness ``C`` (N/m) of crane and hoist rope at the hook: ``dW / dz`` with both
    ropes held (the hoist drum and the luffing winch stopped), from static states of ``sim``'s crane
    (its model and parameters, in still water).

    The statics of a hanging load (the simulator's compiled set-up) choose the rest lengths of the hoist
    rope and of the luffing rope that hang the load at the asked length below the head with the
    asked boom angle.  So four static states: A (load mass ``m``, hanging length ``l``, boom angle
    ``psi``), B (``m + dm``, ``l``, ``psi``), B_l (``m + dm``, ``l + dl``, ``psi``) and B_psi
    (``m + dm``, ``l``, ``psi + dpsi``).  The last three give the rest lengths ``L = (L_hoist,
    L_luff)`` and the hook height ``z`` as linear functions of ``(l, psi)`` at the heavier load; the
    ``(l, psi)`` where ``L`` equals A's ropes gives the hook height ``z_B*`` of the heavier load on
    A's ropes, and ``C = dm g / (z_A - z_B*)``: rope stretch, luffing-rope stretch and the structure's
    deflection (the sdes of the discretisation) in series, first order in ``dm``.

    ``hanging_length`` defaults to the hook 1 m above where it rests on the deck for a ``deck``
    simulator (the state just after lift-off), and to the current head-to-hook distance for a
    ``hanging`` one.  ``m`` is ``sim``'s load mass, ``dm = relative_mass_step m``."""
    if hanging_length is None:
        out = sim.outputs()
        gap = math.dist([out[f"boom_head_{c}"] for c in "xyz"], [out[f"load_{c}"] for c in "xyz"])
        hanging_length = gap - 1.0 if sim.params["load_start"] == "deck" else gap
    length = _check("hanging_length", hanging_length, strict=True)
    m = float(sim.params["load_mass"])
    psi = float(sim.params["initial_boom_angle"])
    dm = _check("relative_mass_step", relative_mass_step, strict=True) * m
    dl = _check("length_step", length_step, strict=True)
    dpsi = _check("angle_step", angle_step, strict=True)
    ropes_a, z_a, a = _hanging(sim, m, length, psi)
    ropes_b, z_b, _ = _hanging(sim, m + dm, length, psi)
    ropes_l, z_l, _ = _hanging(sim, m + dm, length + dl, psi)
    ropes_p, z_p, _ = _hanging(sim, m + dm, length, psi + dpsi)
    jac = np.column_stack([(ropes_l - ropes_b) / dl, (ropes_p - ropes_b) / dpsi])  # dL/d(l, psi)
    step = np.linalg.solve(jac, ropes_a - ropes_b)
    z_b_on_a = z_b + step[0] * (z_l - z_b) / dl + step[1] * (z_p - z_b) / dpsi
    return dm * float(a.model.kernel.par[Par.GRAVITY]) / (z_a - z_b_on_a)


def rope_stiffness(sim: Any, *, hanging_length: float) -> float:
    """The hoist rope alone at the hook, ``n^2 E F / L0`` (N/m): ``n`` falls, ``E F`` of the rope,
    ``L0`` its rest length (drum to hook) with ``sim``'s load hanging ``hanging_length`` below the
    head.  An upper bound of :func:`hook_stiffness` (the crane is in series)."""
    ropes, _, s = _hanging(sim, float(sim.params["load_mass"]), _check("hanging_length", hanging_length, strict=True))
    par = s.model.kernel.par
    return float(par[Par.REEVING]) ** 2 * float(par[Par.HOIST_EF]) / float(ropes[0])
