# Two commands do everything on a fresh machine:
#   make study AIRCRAFT=trainer   — the end-to-end rehearsal study, report under reports/
#   make test                     — the full test suite
# Both create .venv and install the project from pyproject.toml when it is missing.

PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
AIRCRAFT ?= trainer
PYTEST_ARGS ?=

.PHONY: venv test test-long bench study compare-inputs lint clean-venv

$(STAMP): pyproject.toml
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[dev,vlm]'  # vlm: the vortex-lattice check of the prediction (tests)
	@touch $(STAMP)

venv: $(STAMP)

# mypy first ([tool.mypy] in pyproject.toml: toolkit/ type-clean), then pytest; a failure of either (pytest's
# exit 5, no test collected, included) fails the target
test: $(STAMP)
	$(PY) -m mypy
	$(PY) -m pytest $(PYTEST_ARGS)

test-long: $(STAMP)
	$(PY) -m pytest -m long $(PYTEST_ARGS)

bench: $(STAMP)
	$(PY) -m benchmarks

study: $(STAMP)
	@test -f maneuvers/$(AIRCRAFT).toml || { echo "maneuvers/$(AIRCRAFT).toml does not exist; write it with:" \
	  "$(PY) -m toolkit new-study --aircraft $(AIRCRAFT) [--speed-kts V] [--altitude-ft H]"; exit 2; }
	$(PY) -m toolkit study maneuvers/$(AIRCRAFT).toml

compare-inputs: $(STAMP)
	$(PY) -m toolkit compare-inputs maneuvers/$(AIRCRAFT).toml

lint: $(STAMP)
	$(PY) -m ruff check toolkit tests benchmarks

clean-venv:
	rm -rf $(VENV)
