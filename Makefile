# Two commands do all the set-up on a fresh machine with Python 3.11 and pip:
#   make demo   -- create .venv, install, run the whole pipeline on the shipped defaults
#   make test   -- create/update .venv, run the tests
# DDS stays on loopback for everything started from here (only loopback may carry
# traffic on the machines this is developed on; it is also the polite default elsewhere).

PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed-stamp
PYTEST_ARGS ?=
# What a user gets: `pip install '.[test]'` (not editable, no dev extra), so the numpy of a
# plain install (the dev extra's pyfuzzylite holds the dev venv below numpy 2).
USERS_VENV := build/venv-users
USERS_STAMP := $(USERS_VENV)/.installed-stamp

export ROS_AUTOMATIC_DISCOVERY_RANGE := LOCALHOST
unexport ROS_LOCALHOST_ONLY ROS_STATIC_PEERS

.PHONY: venv users-venv demo test test-users lint bench defaults figures results clean

venv: $(STAMP)

$(STAMP): setup.py setup.cfg package.xml $(wildcard launch/*.launch.py config/*.yaml) \
		scripts/sim_node scripts/teleop scripts/trainer scripts/avoidance
	@test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --upgrade --quiet pip
	$(BIN)/python -m pip install --quiet -e '.[dev]'
	@touch $(STAMP)

users-venv: $(USERS_STAMP)

$(USERS_STAMP): setup.py setup.cfg package.xml $(wildcard launch/*.launch.py config/*.yaml) \
		scripts/sim_node scripts/teleop scripts/trainer scripts/avoidance
	@test -x $(USERS_VENV)/bin/python || $(PYTHON) -m venv $(USERS_VENV)
	$(USERS_VENV)/bin/python -m pip install --upgrade --quiet pip
	$(USERS_VENV)/bin/python -m pip install --quiet '.[test]'
	@touch $(USERS_STAMP)

demo: venv
	$(BIN)/fuzzy-avoid demo

test: venv
	$(BIN)/python -m pytest $(PYTEST_ARGS)

# The suite against a user's install (the package code is this tree's, as in `make test`).
test-users: users-venv
	$(USERS_VENV)/bin/python -m pytest $(PYTEST_ARGS)

lint: venv
	$(BIN)/ruff check .
	$(BIN)/mypy

bench: venv
	@fail=; for b in bench/bench_*.py; do echo "== $$b"; $(BIN)/python $$b || fail="$$fail $$b"; done; \
	if [ -n "$$fail" ]; then echo "== exited non-zero (a target missed, or an error):$$fail"; exit 1; fi

# Re-make the shipped bags, default rule base and baselines from a clean tree (slow:
# minutes; see scripts/make_defaults.py). Review `git diff --stat`, then commit.
defaults: venv
	$(BIN)/python scripts/make_defaults.py

# The README's result figures from the JSON under docs/results/ (scripts/readme_figures.py);
# `results` re-runs every experiment at its defaults first (hours: see the README).
figures: venv
	$(BIN)/python scripts/readme_figures.py

results: venv
	$(BIN)/python scripts/readme_figures.py --run

clean:
	rm -rf $(VENV) build *.egg-info .pytest_cache .mypy_cache .ruff_cache
