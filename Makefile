# Two entry points: `make demo` (set up and run the main job) and `make test` (set up and run
# everything CI runs). Both create .venv from nothing; torch is pinned by constraints.txt.
# The demo installs only the distribution (no dev extra); the test setup adds dev, video, sweep.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
HASH   := $(shell cat pyproject.toml constraints.txt | cksum | cut -d' ' -f1)
STAMP  := $(VENV)/.installed-$(HASH)
DEMO_STAMP := $(VENV)/.demo-installed-$(HASH)

.PHONY: setup setup-demo demo test test-fast lint bench clean

$(STAMP): pyproject.toml constraints.txt
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -c constraints.txt -e ".[dev,video,sweep]"
	rm -f $(VENV)/.installed-* $(VENV)/.demo-installed-*; touch $(STAMP) $(DEMO_STAMP)

$(DEMO_STAMP): pyproject.toml constraints.txt
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -c constraints.txt -e .
	rm -f $(VENV)/.demo-installed-*; touch $(DEMO_STAMP)

setup: $(STAMP)

setup-demo: $(DEMO_STAMP)

# The demo's budget includes its setup: measured here and passed in.
demo:
	@start=$$(date +%s); $(MAKE) --no-print-directory setup-demo && \
	$(VENV)/bin/dhkin demo --setup-seconds $$(( $$(date +%s) - start ))

lint: setup
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .
	$(VENV)/bin/mypy

test: lint
	$(PY) -m pytest -q

test-fast: setup
	$(PY) -m pytest -q -m "not slow" -x

bench: setup
	$(PY) -m pip install --quiet -c constraints.txt -e ".[dev,bench]"
	$(PY) benchmarks/fk.py

clean:
	rm -rf $(VENV) .pytest_cache .mypy_cache .ruff_cache .hypothesis
