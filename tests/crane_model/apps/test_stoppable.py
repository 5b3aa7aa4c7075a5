"""Stoppable by construction (issue 23, defect 2): a step needing more RK4 steps than the core's stated
limits is refused when it is set, a sliced run asks its stop predicate after a bounded number of
steps whatever the step, and ``crane-sim run`` ends within 2 s of SIGTERM with what it did written."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import crane_model as cm
from crane_model.api import simulate
from crane_model.api.simulate import check_value
from crane_model.kernels.init_kernels import MAX_STEPS_PER_SECOND

ROOT = Path(__file__).resolve().parents[3]
CRANE_SIM = str(Path(sys.executable).with_name("crane-sim"))
ENV = {**os.environ, "PYTHONPATH": str(ROOT)}  # this tree's crane_model in the child processes


@pytest.fixture(scope="module")
def model():
    return cm.compile_model(cm.load_spec(), "K0W0J0")


def test_defect2_a_tiny_internal_step_is_refused_at_set_up(model):
    """internal_step = 1e-12 was accepted, and the run never ended."""
    for step in (1e-12, 1e-9, 0.5 / MAX_STEPS_PER_SECOND):
        for refuse in (lambda s=step: cm.Simulator(model, internal_step=s),
                       lambda s=step: check_value("internal_step", s)):
            with pytest.raises(cm.InputError, match=f"`internal_step`: too small.*{MAX_STEPS_PER_SECOND:d} RK4 "
                                                    f"steps per simulated second"):
                refuse()
    sim = cm.Simulator(model)
    with pytest.raises(cm.InputError, match="too small"):
        sim.set_internal_step(1e-9)
    assert sim.internal_step == 0.001  # nothing changed
    for fine in (0.0, 0.001, 1.0 / MAX_STEPS_PER_SECOND):  # the simulator's choice, the paper's, the limit
        assert check_value("internal_step", fine) == fine


def test_defect2_a_run_needing_too_many_steps_is_refused(model):
    sim = cm.Simulator(model, internal_step=1e-6)
    with pytest.raises(cm.InputError, match="`t_end`: too far for internal_step = 1e-06 s.*RK4 steps per run"):
        sim.advance(1e5)
    assert sim.t == 0.0


def test_defect2_a_sliced_run_asks_to_stop_every_few_thousand_steps_with_the_same_rows(model):
    """A slice was 1 s of simulated time whatever the step: 1e12 RK4 steps at 1e-12 s."""
    asked = []

    def never() -> bool:
        asked.append(True)
        return False

    sliced = cm.Simulator(model, internal_step=1e-5).run(0.5, output_step=0.01, stop=never)
    whole = cm.Simulator(model, internal_step=1e-5).run(0.5, output_step=0.01)
    assert len(asked) == 3  # 50 rows of 1000 steps in slices of SLICE_STEPS = 20,000 steps (20 rows)
    assert simulate.SLICE_STEPS == 20_000
    for name, column in whole.items():
        np.testing.assert_array_equal(sliced[name], column)  # bit for bit
    with pytest.raises(cm.InputError, match="`output_step`: too long for internal_step"):
        cm.Simulator(model, internal_step=1e-5).run(5.0, output_step=5.0, stop=never)


def test_defect2_crane_sim_run_refuses_a_tiny_step_at_once(tmp_path):
    run = subprocess.run([CRANE_SIM, "run", "--t-end", "0.3", "--set", "internal_step=1e-12", "--out",
                          str(tmp_path), "--no-progress"], capture_output=True, text=True, timeout=600, env=ENV)
    assert run.returncode == 2
    assert "crane-sim: error: `internal_step`: too small, got 1e-12" in run.stderr, run.stderr
    assert "Traceback" not in run.stderr


@pytest.mark.parametrize("step", ["0.001", "1e-6"])
def test_defect2_crane_sim_run_ends_within_2s_of_sigterm_with_its_part_done(tmp_path, step):
    """SIGTERM stops a long run at the finest step allowed as at the paper's, within 2 s of wall time;
    results.csv and the closed MCAP log hold the part done."""
    proc = subprocess.Popen([CRANE_SIM, "run", "--t-end", "3000", "--set", f"internal_step={step}", "--out",
                             str(tmp_path), "--no-progress"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, start_new_session=True, env=ENV)
    try:
        deadline = time.monotonic() + 600  # the model code may compile first
        while not (tmp_path / "results.mcap").exists() and time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.1)
        time.sleep(1.5)  # well into the integration
        sent = time.monotonic()
        proc.send_signal(signal.SIGTERM)
        try:
            _, stderr = proc.communicate(timeout=30)
        finally:
            stopped = time.monotonic() - sent
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    print(f"crane-sim run, internal_step = {step}: ended {stopped:.2f} s after SIGTERM", file=sys.__stderr__)
    assert stopped < 2.0
    assert proc.returncode == 2 and "interrupted by SIGTERM at t = " in stderr and "Traceback" not in stderr
    csv = np.loadtxt(tmp_path / "results.csv", delimiter=",", skiprows=1, ndmin=2)
    assert len(csv) >= 2 and np.all(np.isfinite(csv[:, 0]))
    from mcap.reader import make_reader  # the `ros` extra: make test installs it

    with open(tmp_path / "results.mcap", "rb") as f:  # closed in order: the indexed reader opens it
        assert make_reader(f).get_summary() is not None
