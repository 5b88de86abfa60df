# Two commands set everything up from python3 alone:
#   make reproduce   create .venv from the lock file, then regenerate every result (dvc repro)
#   make test        create .venv from the lock file, then lint and run the test suite
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: setup test reproduce bench lint format lock clean-venv

$(STAMP): requirements.lock pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -r requirements.lock
	$(BIN)/pip install --quiet --no-deps --no-build-isolation -e .
	touch $(STAMP)

setup: $(STAMP)

test: $(STAMP)
	$(BIN)/ruff check traversa tests benchmarks notebooks
	$(BIN)/ruff format --check traversa tests benchmarks notebooks
	$(BIN)/pytest

reproduce: $(STAMP)
	PATH="$(abspath $(BIN)):$$PATH" $(BIN)/dvc repro

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_episodes.py
	$(BIN)/python benchmarks/bench_features.py

lint: $(STAMP)
	$(BIN)/ruff check traversa tests benchmarks notebooks

format: $(STAMP)
	$(BIN)/ruff format traversa tests benchmarks notebooks
	$(BIN)/ruff check --fix traversa tests benchmarks notebooks

# Re-pin the lock file from a fresh resolution of pyproject.toml (needs the registry).
lock:
	rm -rf .venv-lock && $(PYTHON) -m venv .venv-lock
	.venv-lock/bin/pip install --quiet --upgrade pip
	.venv-lock/bin/pip install --quiet ".[dev]"
	.venv-lock/bin/pip freeze --all --exclude traversa --exclude pip > requirements.lock
	rm -rf .venv-lock

clean-venv:
	rm -rf $(VENV)
