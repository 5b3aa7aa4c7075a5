"""Wall time of one Simulator set-up (the static state, the hoist limits, the stability limit), per case.

    python examples/bench_setup.py [CASES] [REPEAT]

CASES is a comma-separated list of discretizations (default K1W1J1,K3W3J3), REPEAT the set-ups timed per
case and load start (default 15); each case is built once first, so its model is compiled and cached and
the kernels are loaded, and the median and the least of the timed set-ups are printed (BENCHMARKS.md).
"""

from __future__ import annotations

import statistics
import sys
import time

import crane_model as cm


def main(argv: list[str]) -> int:
    cases = (argv[0] if argv else "K1W1J1,K3W3J3").split(",")
    repeat = int(argv[1]) if len(argv) > 1 else 15
    for disc in cases:
        for start in ("deck", "hanging"):
            params = {"discretization": disc, "load_start": start}
            cm.build_simulator(params)
            times = []
            for _ in range(repeat):
                t0 = time.perf_counter()
                cm.build_simulator(params)
                times.append(time.perf_counter() - t0)
            print(f"{disc} {start}: median {statistics.median(times) * 1e3:.2f} ms, least {min(times) * 1e3:.2f} ms")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
