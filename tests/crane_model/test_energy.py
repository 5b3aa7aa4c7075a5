"""Energy balance: conserved without damping, never increasing with it."""

import numpy as np

import crane_model as cm

UNDAMPED = {
    "sde": {"damping_time": 0.0},
    "hoist_rope": {"damping_time": 0.0},
    "luffing_rope": {"damping_time": 0.0},
    # the disturbance snaps the hoist rope taut at up to 105 kN m on the drum, beyond the 2.5 M_n = 81 kN m
    # brake, which would slip and dissipate (as it should); here the drum is to be held
    "hoist": {"brake_torque_ratio": 100.0},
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
