"""Run the cranes of OspSystemStructure.xml in libcosim (libcosimpy) with a hoist controller.

    crane-sim build-fmu --out examples/fmu
    python examples/fmu/run_with_libcosim.py

A controller in this script, acting every communication step through
libcosim's override manipulator, hoists each load to 2 m above its start and
holds it there against the base heave of eq. (38): the base's vertical
velocity (output ``base_heave_rate``, what a motion reference unit measures)
fed forward, plus a gentle proportional height loop.
"""

from __future__ import annotations

import sys
from pathlib import Path

from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
from libcosimpy.CosimManipulator import CosimManipulator
from libcosimpy.CosimObserver import CosimObserver

HERE = Path(__file__).resolve().parent
STEP = 0.01  # s, as BaseStepSize in the system structure
GAIN = 0.3  # 1/s: hook speed demand per metre of height error (above about 0.5 the load starts to swing)
LIMIT = 2.0  # m/s, the reference crane's hoist


def main(duration: float = 20.0) -> dict[str, float]:
    log_output_level(CosimLogLevel.ERROR)
    if not (HERE / "OffshoreCrane.fmu").exists():
        sys.exit(f"build the FMU first: crane-sim build-fmu --out {HERE}")
    execution = CosimExecution.from_osp_config_file(osp_path=str(HERE))
    observer = CosimObserver.create_last_value()
    manipulator = CosimManipulator.create_override()
    execution.add_observer(observer)
    execution.add_manipulator(manipulator)
    cranes = {}
    for info in execution.slave_infos():
        index = info.index
        refs = {v.name.decode(): v.reference for v in execution.slave_variables(index)}
        cranes[info.name.decode()] = (index, refs)
    execution.step()  # initializes every crane (Newton statics) and takes the first step
    targets = {name: observer.last_real_values(i, [r["load_z"]])[0] + 2.0 for name, (i, r) in cranes.items()}
    for _ in range(round(duration / STEP) - 1):
        for name, (index, refs) in cranes.items():
            z, heave_rate = observer.last_real_values(index, [refs["load_z"], refs["base_heave_rate"]])
            demand = max(-LIMIT, min(LIMIT, GAIN * (targets[name] - z) - heave_rate))
            manipulator.slave_real_values(index, [refs["hoist_speed_cmd"]], [demand])
        execution.step()
    errors = {}
    for name, (index, refs) in cranes.items():
        z, eta = observer.last_real_values(index, [refs["load_z"], refs["dynamic_coefficient"]])
        errors[name] = z - targets[name]
        print(f"{name}: load z {z:.3f} m (target {targets[name]:.3f} m), dynamic coefficient {eta:.3f}")
    return errors


if __name__ == "__main__":
    main()
