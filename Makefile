# gearsweep: the two set-up commands are `make run` and `make test` (README).
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
GS := $(VENV)/bin/gearsweep
STAMP := $(VENV)/.installed
STAMP_DEV := $(VENV)/.installed-dev
CONFIG ?= configs/sbg_backlash.yaml
JOBS ?=

.PHONY: run test test-slow bench lint plots clean

$(PY):
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip

$(STAMP): pyproject.toml | $(PY)
	$(PY) -m pip install --quiet -e .
	touch $@

$(STAMP_DEV): pyproject.toml | $(PY)
	$(PY) -m pip install --quiet -e '.[dev]'
	touch $@ $(STAMP)

run: $(STAMP)
	$(GS) run $(CONFIG) --overwrite $(if $(JOBS),-j $(JOBS))
	$(GS) plot

test: $(STAMP_DEV)
	$(PY) -m pytest -q

test-slow: $(STAMP_DEV)
	$(PY) -m pytest -q -m slow

bench: $(STAMP)
	$(PY) benchmarks/bench.py
	$(PY) benchmarks/bench_stochastic.py
	$(PY) benchmarks/bench_size.py

lint: $(STAMP_DEV)
	$(VENV)/bin/ruff check gearsweep tests benchmarks
	$(VENV)/bin/ruff format --check gearsweep tests benchmarks

plots: $(STAMP)
	$(GS) plot

clean:
	rm -rf results/*.h5 results/*.partial results/*/ gearsweep/_kernels .pytest_cache \
		benchmarks/_build
	find . -name __pycache__ -type d -prune -not -path './.venv/*' -exec rm -rf {} +
