# The two commands of the README:
#   make reproduce   set up .venv and run the main job on the default synthetic data
#   make test        set up .venv and run the test suite (what CI runs: bash .ci/run)
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: setup reproduce test test-quick bench clean

$(STAMP): pyproject.toml motionlm/lm/_ckernels.c motionlm/planning/_cbound.c motionlm/planning/_csearch.c  # the C extensions are compiled at install
	$(PY) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip
	$(BIN)/pip install -q torch==2.13.0
	$(BIN)/pip install -q -e '.[test]' --config-settings editable_mode=compat \
		|| $(BIN)/pip install -q -e '.[test]'  # compat: a path entry, no import hook at every start (setuptools calls the mode transitional)
	touch $(STAMP)

setup: $(STAMP)

reproduce: $(STAMP)
	$(BIN)/python experiments/reproduce.py

test: $(STAMP)
	$(BIN)/python -m pytest -q -n 2 --dist loadfile --durations=25

test-quick: $(STAMP)
	$(BIN)/python -m pytest -q -n 2 --dist loadfile -m "not slow"

bench: $(STAMP)
	for b in benchmarks/*_bench.py; do $(BIN)/python $$b || exit 1; done

clean:
	rm -rf $(VENV) outputs/* multirun
