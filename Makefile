# Two commands do all set-up on a fresh machine: `make demo` and `make test`.
PYTHON ?= python3.11
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test test-fast lint bench clean

# pip's --no-compile: Python writes each module's bytecode when it first imports it; compiling all of
# site-packages up front doubled the install's time (BENCHMARKS.md, issue 24)
$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet --no-compile -e '.[all,dev]'
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/crane-sim run --scenario paper_section3 --discretization K3W3J3 --out demo
	@echo "the lift: demo/lift.gif (animation), demo/peak_eta.png (the moment of peak eta)"
	$(BIN)/crane-sim run --spec examples/specs/heaving_supply_vessel.toml --out demo/heaving_deck
	$(BIN)/crane-sim build-fmu --out demo
	$(BIN)/crane-sim paper --part section3 --out demo/paper
	$(BIN)/crane-sim sweep examples/sweeps/demo.toml --out demo/sweep --workers 2
	$(BIN)/crane-sim verify --out demo/verification
	$(BIN)/crane-sim build-fmu --native --cpu host --out demo/native
	$(BIN)/crane-sim build-fmu --model vessel --ssp --out examples/ssp
	$(BIN)/python examples/ssp/run_crane_on_vessel.py --duration 20 --slew

test: $(STAMP)
	$(BIN)/python -m ruff check crane_model fmu ros2_node tests examples
	$(BIN)/python -m pytest -q -n auto --dist loadfile tests

# the in-process tests of the core, in under a minute once its kernels are compiled (BENCHMARKS.md)
test-fast: $(STAMP)
	$(BIN)/python -m pytest -q -n auto -m "not slow" tests

bench: $(STAMP)
	$(BIN)/crane-sim bench

clean:
	rm -rf $(VENV) demo build *.egg-info
