"""The pythonfmu FMU starts fast in a fresh host process (issue 15, part 2): its numba cache loads
and the process exits cleanly.  The timing figures are ``crane-sim bench --fmu-start`` (BENCHMARKS.md);
here only a bound generous enough for a loaded machine."""

from __future__ import annotations

from fmu import bench

STARTS = 3  # fresh processes, about 1.2 s each; the abort rates once seen were 1 in 8 (test_host_crashes)
BOUND = 30.0  # s: a compile instead of a cache load takes about 45 s, a cache load under 1 s


def test_fresh_host_processes_load_the_kernels_from_the_cache_and_exit_cleanly(fmu_path):
    for _ in range(STARTS):
        run = bench.fresh_start(fmu_path)  # raises on an exit status other than 0 or anything on stderr
        assert (run["cache_hits"], run["cache_misses"]) == (1, 0)
        assert run["start"] < BOUND
