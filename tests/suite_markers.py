"""The suite's markers and time bounds, one table for every test file (tests/conftest.py applies it).

- ``fmu``: builds or loads an FMU (the ``fmu`` extra); ``ros``: imports rclpy or starts a ROS 2 node;
  ``slow``: starts processes, builds artefacts or runs for more than a few seconds.
  ``pytest -m "not slow"`` runs the rest: the core's in-process tests, under a minute once the kernels
  are compiled (``make test-fast``); ``make test`` runs everything.
- A file's markers hold for each of its tests; ``TESTS`` adds markers to single tests of a file that is
  otherwise fast (by the name of the test function, parametrized or not).
- Every test has pytest-timeout's bound of 300 s (pyproject.toml) unless ``TIMEOUTS`` gives its file or
  test a longer one: the cold builds of an FMU (1-4 min of compiling, more on a loaded machine) happen in
  the set-up of a file's first test, which the bound includes.

tests/test_suite_markers.py checks that every test file is in ``FILES`` (so that no new file is fast by
accident) and that every name here exists.
"""

from __future__ import annotations

FMU, ROS, SLOW = "fmu", "ros", "slow"

FILES: dict[str, tuple[str, ...]] = {
    # the core's in-process tests
    "crane_model/apps/paper/test_paper_cases.py": (SLOW,),
    "crane_model/apps/paper/test_paper_command.py": (SLOW,),
    "crane_model/apps/paper/test_paper_metrics.py": (),
    "crane_model/apps/sweep/test_annual.py": (),
    "crane_model/apps/sweep/test_case.py": (),
    "crane_model/sea/test_geometry.py": (),
    "crane_model/sea/test_input_fuzz.py": (),
    "crane_model/sea/test_lift.py": (),
    "crane_model/apps/sweep/test_operability.py": (),
    "crane_model/apps/sweep/test_operability_report.py": (),
    "crane_model/sea/test_raos.py": (),
    "crane_model/sea/test_standards.py": (),
    "crane_model/apps/sweep/test_statistics.py": (),
    "crane_model/apps/sweep/test_sweep.py": (SLOW,),  # real Dask schedulers and workers
    "crane_model/apps/sweep/test_sweep_file.py": (),
    "crane_model/apps/sweep/test_sweep_inputs.py": (),
    "crane_model/apps/sweep/test_tables.py": (),
    "crane_model/sea/test_vessel.py": (),
    "crane_model/sea/test_vessel_motion.py": (),
    "crane_model/sea/test_waves.py": (),
    "crane_model/apps/test_animation.py": (SLOW,),  # GIFs of simulated runs
    "crane_model/test_base_pose.py": (),
    "crane_model/test_beam.py": (),
    "crane_model/test_boundary.py": (),
    "crane_model/test_brake_friction.py": (),
    "crane_model/apps/test_cli.py": (),
    "crane_model/apps/test_cli_fuzz.py": (ROS, SLOW),
    "crane_model/apps/test_command_stop.py": (FMU, ROS, SLOW),  # every command in its own process, SIGTERM
    "crane_model/test_docs.py": (),
    "crane_model/kernels/test_dynamics.py": (),
    "crane_model/test_energy.py": (),
    "crane_model/test_equivalent_pedestal.py": (),
    "crane_model/test_files.py": (),
    "crane_model/test_fuzz.py": (),
    "crane_model/kernels/test_init_kernels.py": (),
    "crane_model/test_integrators.py": (),
    "crane_model/kernels/test_jit.py": (),
    "crane_model/test_layering.py": (),
    "crane_model/test_parameter_route.py": (),
    "crane_model/test_limits.py": (),
    "crane_model/test_modal.py": (),
    "crane_model/test_outputs.py": (),
    "crane_model/apps/test_progress.py": (),
    "crane_model/apps/test_report.py": (),
    "crane_model/test_rollout.py": (),
    "crane_model/test_ropes.py": (),
    "crane_model/test_signals.py": (),
    "crane_model/test_simulate.py": (),
    "crane_model/test_spec.py": (),
    "crane_model/test_statics.py": (),
    "crane_model/apps/test_stoppable.py": (SLOW,),
    "crane_model/apps/test_subcommand_flags_fuzz.py": (FMU, ROS, SLOW),
    "crane_model/apps/test_sweep_stop.py": (SLOW,),
    "crane_model/apps/test_verify.py": (SLOW,),
    "crane_model/test_with_sea.py": (),
    # the FMI adapter
    "fmu/native_calls/test_native_fmi_calls.py": (FMU, SLOW),
    "fmu/test_build_cache.py": (FMU,),
    "fmu/test_fmi_calls.py": (FMU, SLOW),
    "fmu/test_fmu.py": (FMU, SLOW),
    "fmu/test_fmu3.py": (FMU, SLOW),
    "fmu/test_fmu_checks.py": (FMU, SLOW),
    "fmu/test_fmu_start.py": (FMU, SLOW),
    "fmu/test_fmu_state_bytes.py": (FMU, SLOW),
    "fmu/test_fuzz_calls.py": (FMU, SLOW),
    "fmu/test_fuzz_vessel_calls.py": (FMU, SLOW),
    "fmu/test_host_crashes.py": (FMU, SLOW),
    "fmu/test_native_fmu.py": (FMU, SLOW),
    "fmu/test_step_limits.py": (FMU, SLOW),
    "fmu/test_vessel_fmu.py": (FMU, SLOW),
    # the ROS 2 adapter
    "ros2_node/test_cdr.py": (ROS,),  # mcap_ros2 (the `ros` extra) is the reference
    "ros2_node/test_live.py": (SLOW,),
    "ros2_node/test_live_clients.py": (SLOW,),
    "ros2_node/test_mcap_log.py": (ROS, SLOW),  # a simulated run logged to MCAP first
    "ros2_node/test_node.py": (ROS, SLOW),
    "ros2_node/test_node_bench.py": (ROS, SLOW),
    "ros2_node/test_node_help.py": (ROS, SLOW),
    "ros2_node/test_node_live.py": (ROS, SLOW),
    "ros2_node/test_node_log.py": (ROS, SLOW),
    "ros2_node/test_node_param_fuzz.py": (ROS, SLOW),
    "ros2_node/test_node_stop.py": (ROS, SLOW),
    "ros2_node/test_replay.py": (ROS, SLOW),  # a simulated run logged to MCAP first
    "ros2_node/test_replay_files.py": (ROS, SLOW),
    "ros2_node/test_replay_fuzz.py": (ROS, SLOW),  # a simulated run logged to MCAP first
    "ros2_node/test_replay_recover.py": (ROS, SLOW),  # a simulated run logged to MCAP first
    "ros2_node/test_run_log.py": (ROS, SLOW),
    "ros2_node/test_run_record_log.py": (ROS, SLOW),  # a simulated run logged to MCAP first
    "ros2_node/test_std_messages.py": (ROS, SLOW),
    "ros2_node/test_topics.py": (ROS, SLOW),  # a simulated run logged to MCAP first
    "ros2_node/test_two_cranes.py": (ROS, SLOW),
    # API = CLI = FMU = node, bit for bit
    "test_one_behaviour.py": (FMU, ROS, SLOW),
    "test_suite_markers.py": (),
}

# single slow tests of files that are otherwise fast: "file::test function" (over 3 s at load 4, the
# durations of `pytest --durations=0` beside other work; BENCHMARKS.md "The test suite")
TESTS: dict[str, tuple[str, ...]] = {
    "fmu/test_build_cache.py::test_a_second_build_of_the_same_sources_is_the_sessions_fmu": (SLOW,),  # builds one
    "crane_model/apps/sweep/test_annual.py::test_generated_files_give_a_result_or_one_error_line": (SLOW,),
    "crane_model/apps/sweep/test_operability_report.py::"
    "test_readme_operability_table_is_a_fresh_run_of_the_stated_sweep": (SLOW,),
    "crane_model/sea/test_vessel_motion.py::"
    "test_in_waves_the_two_way_run_differs_from_the_one_way_run_as_the_crane_mass_predicts": (SLOW,),
    "crane_model/sea/test_vessel_motion.py::"
    "test_slewing_the_load_90_deg_in_calm_water_heels_the_vessel_by_m_g_r_over_delta_g_gm": (SLOW,),
    "crane_model/sea/test_vessel_motion.py::"
    "test_the_jacobi_coupling_is_stable_and_first_order_in_the_communication_step": (SLOW,),
    "crane_model/test_beam.py::test_tip_deflection_under_a_tip_force": (SLOW,),
    "crane_model/apps/test_cli.py::test_run_summary_keeps_compilation_out_of_the_real_time_factor": (SLOW,),
    "crane_model/apps/test_cli.py::test_run_summary_warns_when_a_drive_reaches_a_limit": (SLOW,),
    "crane_model/apps/test_cli.py::test_run_without_a_log_writer_writes_no_mcap_and_says_which_extra": (SLOW,),
    "crane_model/apps/test_cli.py::test_run_writes_csv_and_plots": (SLOW,),
    "crane_model/apps/test_cli.py::test_run_writes_to_every_log_writer": (SLOW,),
    "crane_model/kernels/test_dynamics.py::test_base_wrench_closes_the_momentum_balance_like_h_squared": (SLOW,),
    "crane_model/kernels/test_dynamics.py::test_fast_equals_reference_on_random_states": (SLOW,),
    "crane_model/test_fuzz.py::test_spec_dicts_load_or_say_what_is_wrong": (SLOW,),
    "crane_model/test_layering.py::test_a_command_that_needs_a_missing_extra_names_it": (SLOW,),
    "crane_model/test_layering.py::test_bench_runs_the_core_part_without_the_extras": (SLOW,),
    "crane_model/test_layering.py::test_no_module_of_the_core_imports_an_adapter": (SLOW,),
    "crane_model/test_layering.py::test_run_needs_no_extra": (SLOW,),
    "crane_model/test_layering.py::test_the_core_uses_no_module_outside_its_dependencies": (SLOW,),
    "crane_model/test_layering.py::test_verify_writes_its_report_without_the_plot_extra": (SLOW,),
    "crane_model/test_limits.py::test_luffing_stops_at_both_end_stops_and_backs_off_again": (SLOW,),
}

# s, longer bounds than pyproject's 300 s: a file's cold FMU builds, or a test's long subprocesses
TIMEOUTS: dict[str, float] = {
    "crane_model/apps/test_command_stop.py": 900,
    "crane_model/apps/test_stoppable.py": 600,
    "crane_model/apps/test_sweep_stop.py": 600,
    "fmu/native_calls/test_native_fmi_calls.py": 1200,
    "fmu/test_build_cache.py": 1200,
    "fmu/test_fmi_calls.py": 1200,
    "fmu/test_fmu.py": 1200,
    "fmu/test_fmu3.py": 1200,
    "fmu/test_fmu_checks.py": 1200,
    "fmu/test_fmu_start.py": 1200,
    "fmu/test_fmu_state_bytes.py": 1200,
    "fmu/test_fuzz_calls.py": 1200,
    "fmu/test_fuzz_vessel_calls.py": 1200,
    "fmu/test_host_crashes.py": 1200,
    "fmu/test_native_fmu.py": 1200,
    "fmu/test_step_limits.py": 1200,
    "fmu/test_vessel_fmu.py": 1200,
    "test_one_behaviour.py": 1200,
}

# files whose tests arm SIGALRM themselves: pytest-timeout watches them from a thread instead
THREAD_TIMEOUT = ("crane_model/apps/test_subcommand_flags_fuzz.py",)

# The order the workers take the files in (pytest-xdist hands out whole files, in the order collected):
# the longest that need no FMU first, so that no long file starts last and runs alone at the end (the
# 100 s soak did, 90 s of a 440 s run); the files that need an FMU last, so that the background build of
# the suite's FMUs (tests/fmu/artefacts.py) is done before they ask. The rest between, as collected.
FIRST = (
    "ros2_node/test_node_log.py",
    "ros2_node/test_node.py",
    "ros2_node/test_live_clients.py",
    "ros2_node/test_node_stop.py",
    "ros2_node/test_run_log.py",
    "ros2_node/test_replay_fuzz.py",
    "crane_model/sea/test_vessel_motion.py",
    "crane_model/apps/paper/test_paper_command.py",
    "crane_model/apps/test_cli_fuzz.py",
)


def rank(file: str) -> tuple[int, int]:
    """Where ``file`` goes in the run's order: the long ones first (in FIRST's order), then the rest,
    then those that need an FMU."""
    if file in FIRST:
        return 0, FIRST.index(file)
    return (2 if FMU in FILES.get(file, ()) else 1), 0
