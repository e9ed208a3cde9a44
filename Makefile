# dpexp: `make help` lists the targets. Everything runs inside a local virtual environment (.venv).
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
# make vessels: MSS is a folder with MSS's supply.mat, semisub.mat and their *ABC.mat fits, MSS_COMMIT the
# commit of cybergalactic/MSS they come from (HYDRO/vessels_shipx/supply, HYDRO/vessels_wamit/semisub)
MSS        ?= ../shared/mss
MSS_COMMIT ?= 736a3d1
VESSELS    := dpexp/data/vessels

.DEFAULT_GOAL := help
.PHONY: help install run test test-fast lint bench report capability tune vessels clean

help:  ## list the targets
	@grep -E '^[a-z-]+:.*## ' $(MAKEFILE_LIST) | awk -F':.*## ' '{printf "  make %-10s %s\n", $$1, $$2}'

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip
	$(BIN)/pip install -q -e ".[dev]"
	@touch $(STAMP)

install: $(STAMP)  ## create .venv and install dpexp with its test tools

run: $(STAMP)  ## one run on the embedded defaults (the paper's Example 1) into runs/
	$(BIN)/dpexp run

# one pytest-xdist worker per CPU; tests marked with one xdist_group share a worker (and its fixtures)
XDIST := -n auto --dist loadgroup

test: $(STAMP)  ## the whole test suite (slow tests included), as CI runs it
	$(BIN)/pytest -q $(XDIST)

test-fast: $(STAMP)  ## the test suite without the tests marked slow
	$(BIN)/pytest -q $(XDIST) -m "not slow"

report: $(STAMP)  ## the paper's Table 1 and Figs. 1-2 into runs/report (runs what is missing)
	$(BIN)/dpexp report

capability: $(STAMP)  ## DP capability (static, dynamic) of the supply ship, PID and proposed law, into runs/capability
	$(BIN)/dpexp capability -m controller=pid,proposed ship=supply observer=passive actuators=thrusters

tune: $(STAMP)  ## the README's worked Optuna study (K1, K2 scales for the paper's 90 s) into runs/tune
	$(BIN)/dpexp tune

bench: $(STAMP)  ## the performance benchmark (writes runs/bench/bench.json)
	$(BIN)/python -m dpexp.apps.bench

vessels: $(STAMP)  ## rebuild the shipped vessel files (dpexp/data/vessels/*.h5) from MSS=DIR (default ../shared/mss)
	$(BIN)/dpexp ship convert $(MSS)/supply.mat --out $(VESSELS)/supply.h5 --mss-commit $(MSS_COMMIT)
	$(BIN)/dpexp ship convert $(MSS)/semisub.mat --out $(VESSELS)/semisub.h5 --mss-commit $(MSS_COMMIT)

lint: $(STAMP)  ## ruff
	$(BIN)/ruff check .

clean:  ## remove caches and build files (keeps runs/ and .venv)
	rm -rf build dist *.egg-info .pytest_cache .ruff_cache .hypothesis
	find . -name __pycache__ -type d -prune -not -path './.venv/*' -exec rm -rf {} +
