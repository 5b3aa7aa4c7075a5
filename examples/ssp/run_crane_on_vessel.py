"""Run the crane on its vessel (crane_on_vessel.ssp, or OspSystemStructure.xml) in libcosim.

    crane-sim build-fmu --model vessel --ssp --out examples/ssp
    python examples/ssp/run_crane_on_vessel.py [--osp] [--duration 60] [--slew]

libcosim's fixed-step master (Jacobi: both FMUs step from the other's outputs at the start of the
step, held; no extrapolation) couples them two-way at the step of the system file (10 ms). With
``--slew`` the crane slews its load by 90 deg toward port from t = 2 s over 40 s (a sin^2 speed
profile, through libcosim's override manipulator), and the vessel heels by m g r / (Delta g GM).
Prints the foot's mean and RMS roll and heave and the load's height.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
from libcosimpy.CosimManipulator import CosimManipulator
from libcosimpy.CosimObserver import CosimObserver

HERE = Path(__file__).resolve().parent
STEP = 0.01  # s, as in the system files
RAMP = 40.0  # s, the slewing profile


def slew_speed(t: float) -> float:
    """The slewing speed demand (rad/s): sin^2 from 2 s over RAMP, a quarter turn in all."""
    if not 2.0 < t < 2.0 + RAMP:
        return 0.0
    return math.pi / RAMP * math.sin(math.pi * (t - 2.0) / RAMP) ** 2


def main(argv: list[str] | None = None) -> dict[str, float]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--osp", action="store_true", help="load OspSystemStructure.xml instead of the .ssp")
    parser.add_argument("--duration", type=float, default=60.0, help="s (default: %(default)s)")
    parser.add_argument("--slew", action="store_true", help="slew the load by 90 deg")
    args = parser.parse_args(argv)
    log_output_level(CosimLogLevel.ERROR)
    source = HERE / ("OspSystemStructure.xml" if args.osp else "crane_on_vessel.ssp")
    needed = [HERE / "OffshoreCrane.fmu", HERE / "Vessel.fmu"] if args.osp else [source]
    if not all(p.exists() for p in needed):
        sys.exit(f"build the system first: crane-sim build-fmu --model vessel --ssp --out {HERE}")
    if args.osp:
        execution = CosimExecution.from_osp_config_file(osp_path=str(HERE))
    else:
        execution = CosimExecution.from_ssp_file(ssp_path=str(source))
    observer = CosimObserver.create_last_value()
    manipulator = CosimManipulator.create_override()
    execution.add_observer(observer)
    execution.add_manipulator(manipulator)
    index = {info.name.decode(): info.index for info in execution.slave_infos()}
    refs = {name: {v.name.decode(): v.reference for v in execution.slave_variables(i)} for name, i in index.items()}
    crane, vessel = index["crane"], index["vessel"]
    names = ["base_roll", "base_z"]
    sums = {n: [0.0, 0.0] for n in names}
    steps = round(args.duration / STEP)
    for k in range(steps):
        if args.slew:
            manipulator.slave_real_values(crane, [refs["crane"]["slew_speed_cmd"]], [slew_speed(k * STEP)])
        execution.step()
        values = observer.last_real_values(vessel, [refs["vessel"][n] for n in names])
        for n, v in zip(names, values, strict=True):
            sums[n][0] += v
            sums[n][1] += v * v
    result = {}
    for n in names:
        mean = sums[n][0] / steps
        result[f"{n}_mean"] = mean
        result[f"{n}_rms"] = math.sqrt(sums[n][1] / steps)
    load_z, slew = observer.last_real_values(crane, [refs["crane"]["load_z"], refs["crane"]["slew_angle"]])
    result.update(load_z=load_z, slew_angle=slew)
    print(f"t = {args.duration:g} s: foot roll mean {math.degrees(result['base_roll_mean']):.4f} deg, "
          f"RMS {math.degrees(result['base_roll_rms']):.4f} deg; heave mean {result['base_z_mean']:.4f} m, "
          f"RMS {result['base_z_rms']:.4f} m; slew {math.degrees(slew):.1f} deg, load z {load_z:.3f} m")
    return result


if __name__ == "__main__":
    main()
