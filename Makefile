# Two commands do all set-up on a fresh machine: `make demo` and `make test`.
PYTHON ?= python3.11
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
DEMO_PARTS := demo-lift demo-fmu demo-native demo-heaving-deck demo-paper demo-sweep demo-verification demo-ssp

.PHONY: demo $(DEMO_PARTS) test test-fast lint bench clean

# pip's --no-compile: Python writes each module's bytecode when it first imports it; compiling all of
# site-packages up front doubled the install's time (BENCHMARKS.md, issue 24)
$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet --no-compile -e '.[all,dev]'
	touch $(STAMP)

# `make demo`: the main job first, the section-3 lift (it compiles the core's kernels into numba's
# cache), then the tour. Its parts run two at a time (-j2, one a core): the FMUs compile their own
# copies of the kernels beside the lift; the runs of the tour wait for the lift's compiled kernels
# rather than compile them again. Each part's output is printed whole when it ends (--output-sync).

demo: $(STAMP)
	@$(MAKE) --no-print-directory -j2 --output-sync=target $(DEMO_PARTS)
	@echo "make demo: the lift demo/lift.gif (animation), demo/peak_eta.png (the moment of peak eta), demo/results.csv, demo/results.mcap; the tour: demo/OffshoreCrane.fmu, demo/native/, demo/heaving_deck/, demo/paper/report.md, demo/sweep/, demo/verification/report.md, examples/ssp/crane_on_vessel.ssp"

demo-lift: $(STAMP)
	$(BIN)/crane-sim run --scenario paper_section3 --discretization K3W3J3 --out demo --no-progress

demo-fmu: $(STAMP)
	$(BIN)/crane-sim build-fmu --out demo

demo-native: $(STAMP)
	$(BIN)/crane-sim build-fmu --native --cpu host --out demo/native

demo-heaving-deck: demo-lift
	$(BIN)/crane-sim run --spec examples/specs/heaving_supply_vessel.toml --out demo/heaving_deck --no-progress

demo-paper: demo-lift
	$(BIN)/crane-sim paper --part section3 --out demo/paper

demo-sweep: demo-lift
	$(BIN)/crane-sim sweep examples/sweeps/demo.toml --out demo/sweep --workers 2

demo-verification: demo-lift
	$(BIN)/crane-sim verify --out demo/verification

demo-ssp: demo-fmu
	$(BIN)/crane-sim build-fmu --model vessel --ssp --out examples/ssp
	$(BIN)/python examples/ssp/run_crane_on_vessel.py --duration 20 --slew

# pytest-xdist workers for `make test`: two a core, as many tests wait on processes that run at real
# time (ROS nodes, FMU hosts, the SIGTERM checks) more than they compute (BENCHMARKS.md, issue 24)
TEST_WORKERS ?= $(shell echo $$(( 2 * $$(nproc) )))

test: $(STAMP)
	$(BIN)/python -m ruff check crane_model fmu ros2_node tests examples
	$(BIN)/python -m pytest -q -n $(TEST_WORKERS) --dist loadfile tests

# the in-process tests of the core, in under a minute once its kernels are compiled (BENCHMARKS.md)
test-fast: $(STAMP)
	$(BIN)/python -m pytest -q -n auto -m "not slow" tests

bench: $(STAMP)
	$(BIN)/crane-sim bench

clean:
	rm -rf $(VENV) demo build *.egg-info
