"""Natural modes of the linearised equations against the pendulum and against free vibration of
the nonlinear equations (a second formulation of the same model)."""

from __future__ import annotations

import math

import numpy as np

from ...api.compile import compile_model
from ...api.modal import natural_modes, structural_modes
from ...api.simulate import SimState, Simulator
from ...api.spec import load_spec
from .core import CheckResult, rel, table

SWAY_CASES = (("K0W0J0", 30.0), ("K1W1J1", 60.0))
FREE_CASES = ("K0W0J0", "K1W1J1")


def hanging(case: str, length: float) -> Simulator:
    model = compile_model(load_spec(), case)
    return Simulator(model, load_start="hanging", hanging_rope_length=length, base_motion="none",
                     hoist_drive="kinematic", internal_step=0.0)


def sway_modes_are_the_pendulum() -> CheckResult:
    """The two sway modes of the linearised crane with a hanging load have the pendulum's frequency."""
    rows, worst, ok = [], 0.0, True
    for case, length in SWAY_CASES:
        modes = natural_modes(hanging(case, length))
        sway = [m for m in modes if m.is_sway]
        others = structural_modes(hanging(case, length))
        pendulum = math.sqrt(load_spec().environment.gravity / length) / (2 * math.pi)
        errors = [rel(m.frequency, pendulum) for m in sway]
        ok &= len(sway) == 2 and all(abs(e) <= 0.01 for e in errors) and all(m.sway_share > 0.99 for m in sway)
        ok &= len(others) == len(modes) - 2 and all(m.sway_share < 0.01 for m in others)
        ok &= [m.frequency for m in others] == sorted(m.frequency for m in others)
        worst = max([worst, *map(abs, errors)])
        rows.append((case, f"{length:g}", f"{pendulum:.5f}", ", ".join(f"{m.frequency:.5f}" for m in sway),
                     ", ".join(f"{e:+.3%}" for e in errors), f"{min(m.sway_share for m in sway):.4f}"))
    return CheckResult(
        title="Sway modes = pendulum",
        checked="the two sway modes of the linearised crane with a hanging load (rigid K0W0J0 on 30 m, "
                "flexible K1W1J1 on 60 m): frequency and the load's share of the motion",
        reference="small-swing pendulum, f = sqrt(g / L) / (2 pi), L the hanging length",
        tolerance="1 % (the boom head is elastic, not a fixed pivot: a few 0.1 % at most); exactly two sway "
                  "modes, each > 99 % load sway, every other mode < 1 %",
        measured=f"worst frequency error {worst:+.3%}",
        passed=bool(ok),
        values={"worst": worst, "ok": float(ok)},
        details=table(("case", "L (m)", "pendulum f (Hz)", "sway modes f (Hz)", "error", "sway share"), rows),
    )


def _zero_crossing_frequency(t: np.ndarray, x: np.ndarray) -> float:
    x = x - x.mean()
    idx = np.nonzero(np.sign(x[:-1]) * np.sign(x[1:]) < 0)[0]
    # linear interpolation of each crossing
    tc = t[idx] - x[idx] * (t[idx + 1] - t[idx]) / (x[idx + 1] - x[idx])
    return float((len(tc) - 1) / (2 * (tc[-1] - tc[0])))


def structural_mode_free_vibration() -> CheckResult:
    """The nonlinear model started along its lowest structural mode vibrates at that mode's frequency."""
    rows, errors = [], {}
    for case in FREE_CASES:
        sim = hanging(case, 40.0)
        mode = structural_modes(sim)[0]
        ns = sim.model.n_struct
        state = sim.get_state()
        y = state.y.copy()
        amplitude = 0.01  # m of load z: small enough to stay linear
        y[: ns + 3] += amplitude / abs(mode.shape[ns + 2]) * mode.shape
        sim.set_state(SimState(state.t, y, state.inputs, state.base_in))
        periods = 10
        hist = sim.run(periods / mode.frequency, output_step=0.002)
        measured = _zero_crossing_frequency(hist["time"], hist["load_z"])
        errors[case] = rel(measured, mode.frequency)
        rows.append((case, f"{mode.frequency:.5f}", f"{measured:.5f}", f"{errors[case]:+.3%}"))
    worst = max(errors.values(), key=abs)
    return CheckResult(
        title="Lowest structural mode = free vibration",
        checked="frequency of the nonlinear model started 1 cm along its lowest non-sway mode (load on 40 m; "
                "zero crossings of load z over 10 periods), K0W0J0 and K1W1J1",
        reference="the linearised model's eigenvalue (a second formulation: eigen-analysis against time "
                  "integration of the nonlinear equations)",
        tolerance="1 % (the rope damping lowers the damped frequency by sqrt(1 - zeta^2), 0.16 % for the rigid "
                  "crane; the crossings are interpolated at 2 ms rows)",
        measured=f"worst error {worst:+.3%}",
        passed=all(abs(e) <= 0.01 for e in errors.values()),
        values={f"error_{case}": e for case, e in errors.items()},
        details=table(("case", "eigenvalue f (Hz)", "free vibration f (Hz)", "error"), rows),
    )
