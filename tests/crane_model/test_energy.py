"""Energy balance: conserved without damping, never increasing with it."""

import numpy as np

import crane_model as cm

UNDAMPED = {
    "sde": {"damping_time": 0.0},
    "hoist_rope": {"damping_time": 0.0},
    "luffing_rope": {"damping_time": 0.0},
}


def _disturbed(spec, name, step):
    model = cm.compile_model(spec, name)
    sim = cm.Simulator(model, load_start="hanging", base_motion="none", hoist_drive="kinematic",
                       internal_step=step)
    state = sim.get_state()
    y = state.y.copy()
    rng = np.random.default_rng(3)
    y[model.i_load] += 0.3  # displaced load (swing)
    y[model.i_load + 2] -= 0.02  # and stretched rope
    y[model.nq : model.nq + model.n_struct] += 0.01 * rng.standard_normal(model.n_struct)
    sim.set_state(cm.SimState(state.t, y, state.inputs, state.base_in))
    return model, sim


def test_energy_conserved_without_damping():
    model, sim = _disturbed(cm.load_spec(overrides=UNDAMPED), "K2W2J2", 2.5e-4)
    hist = sim.run(20.0, output_step=0.05)
    energy = hist["energy_total"]
    drift = np.abs(energy - energy[0]).max()
    assert drift < 1e-6 * abs(energy[0])
    # stricter: against the energy of the disturbance itself
    disturbance = energy[0] - cm.Simulator(model, load_start="hanging", base_motion="none",
                                           hoist_drive="kinematic").outputs()["energy_total"]
    assert disturbance > 1e3
    assert drift < 1e-3 * disturbance


def test_energy_never_increases_with_damping():
    _, sim = _disturbed(cm.load_spec(), "K2W2J2", 5e-4)
    hist = sim.run(10.0, output_step=0.01)
    energy = hist["energy_total"]
    assert np.diff(energy).max() <= 1e-9 * abs(energy[0])
    assert energy[-1] < energy[0]


def _equivalent_swing(step):
    """The section-4 equivalent pedestal swinging undamped after a kick of the pedestal top (drives
    held): the largest |E(t) - E(0)| over 4 s and the disturbance energy E(0) - E(rest)."""
    model = cm.compile_model(cm.load_spec(overrides=UNDAMPED), "K0W1J1", pedestal_model="equivalent")
    sim = cm.Simulator(model, load_start="hanging", base_motion="none", hoist_drive="kinematic",
                       internal_step=step)
    rest = sim.outputs()["energy_total"]
    state = sim.get_state()
    y = state.y.copy()
    # 20 mrad/s on the bending rates: the top's tilt swings over 0.9-2.9 mrad, across rows 3-7 of
    # Table 1 (the law's knots), so the test sees the law between and at its knots
    y[model.nq] += 2e-2
    y[model.nq + 1] += 1e-2
    sim.set_state(cm.SimState(state.t, y, state.inputs, state.base_in))
    hist = sim.run(4.0, output_step=0.01)
    energy = hist["energy_total"]
    tilt = hist["pedestal_top_tilt"]
    knots = [r.phi for r in cm.equivalent_pedestal()]
    assert sum(tilt.min() < k < tilt.max() for k in knots) >= 4  # the swing passes knots
    return np.abs(energy - energy[0]).max(), energy[0] - rest


def test_equivalent_pedestal_energy_is_conserved_like_rk4():
    """Issue 14: the equivalent pedestal is a Lagrangian system (V = integral of M dphi, l(1,0)(phi) in
    the kinematics, mass and inertia following l(1,0)): without damping its energy drifts only by RK4's
    error, which falls like h^4 (halving the step: 16; > 10 leaves room for the higher-order terms at
    these steps, while a modelling inconsistency would not fall at all and a C2-only law falls like h^3,
    ratio 8; measured 30) and is below 1e-6 of the disturbance at the default step (measured 6e-9 of
    12 kJ).  Below Table 1's first row the law is much stiffer and more curved (it must reach row 1's
    secant 7.48e9 from EI/H): a swing through there needs a smaller step for the same accuracy."""
    coarse, disturbance = _equivalent_swing(2e-3)
    fine, same = _equivalent_swing(1e-3)  # the signal table's default internal_step
    assert same == disturbance and disturbance > 1e4  # J
    assert coarse / fine > 10.0
    assert fine < 1e-6 * disturbance
