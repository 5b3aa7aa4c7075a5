"""Lift the load off the supply-vessel deck with FMPy and an input signal.

    crane-sim build-fmu --out build
    python examples/fmu/lift_with_fmpy.py build/OffshoreCrane.fmu

The hoist command steps to 0.7 m/s at t = 1 s (torque-driven hoist, the paper's
section-3 lift with the base heaving by eq. 33); the script prints the peak
dynamic coefficient and the lift-off time and writes lift.csv.
"""

from __future__ import annotations

import sys

import numpy as np
from fmpy import simulate_fmu
from fmpy.util import write_csv


def main(fmu: str) -> None:
    signal = np.array([(0.0, 0.0), (1.0, 0.0), (1.0, 0.7), (20.0, 0.7)],
                      dtype=[("time", np.float64), ("hoist_speed_cmd", np.float64)])
    result = simulate_fmu(
        fmu, stop_time=20.0, step_size=0.01, output_interval=0.01, input=signal,
        start_values={"discretization": "K1W1J1", "load_start": "deck", "rope_slack": 0.75,
                      "hoist_drive": "torque", "base_motion": "paper_eq33"},
        output=["load_z", "hoist_rope_force", "dynamic_coefficient", "load_on_deck"],
    )
    off = np.flatnonzero(~result["load_on_deck"].astype(bool))
    lift_off = result["time"][off[0]] if off.size else float("nan")
    print(f"lift-off at t = {lift_off:.2f} s; peak dynamic coefficient {result['dynamic_coefficient'].max():.3f}; "
          f"load z from {result['load_z'][0]:.2f} m to {result['load_z'][-1]:.2f} m")
    write_csv("lift.csv", result)


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "OffshoreCrane.fmu")
