# gearsweep: the two set-up commands are `make run` and `make test` (README).
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
GS := $(VENV)/bin/gearsweep
STAMP := $(VENV)/.installed
STAMP_DEV := $(VENV)/.installed-dev
CONFIG ?= configs/sbg_backlash.yaml
JOBS ?=

.PHONY: run test test-slow bench lint plots reproduce clean bytecode

$(PY):
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip

$(STAMP): pyproject.toml | $(PY)
	$(PY) -m pip install --quiet -e .
	touch $@

$(STAMP_DEV): pyproject.toml | $(PY)
	$(PY) -m pip install --quiet -e '.[dev]'
	touch $@ $(STAMP)

# The package's bytecode, written even where PYTHONDONTWRITEBYTECODE is set (container images
# often set it; an editable install leaves no .pyc): without it every `gearsweep` command
# compiles its ~55 modules from source again (median start-up 1.035 s without, 0.905 s with;
# benchmarks/README.md, "Start-up"). Up to date: a stat per file.
bytecode: | $(PY)
	$(PY) -m compileall -q gearsweep

run: $(STAMP) bytecode
	$(GS) run $(CONFIG) --overwrite $(if $(JOBS),-j $(JOBS))
	$(GS) plot

# the suite on every core (pytest-xdist), a test file per worker: the files that share a
# compiled kernel or a session fixture stay together; TEST_JOBS=0 runs it in this process
TEST_JOBS ?= auto
test: $(STAMP_DEV) bytecode
	$(PY) -m pytest -q -n $(TEST_JOBS) --dist loadfile --durations=25

test-slow: $(STAMP_DEV) bytecode
	$(PY) -m pytest -q -m slow -n $(TEST_JOBS) --dist loadfile

bench: $(STAMP) bytecode
	$(PY) benchmarks/bench.py
	$(PY) benchmarks/bench_stochastic.py
	$(PY) benchmarks/bench_size.py
	$(PY) benchmarks/bench_models.py
	$(PY) benchmarks/bench_steps.py
	$(PY) benchmarks/bench_ensemble.py
	$(PY) benchmarks/bench_scaling.py

lint: $(STAMP_DEV)
	$(VENV)/bin/ruff check gearsweep tests benchmarks
	$(VENV)/bin/ruff format --check gearsweep tests benchmarks

# Every seed study (docs/reproduction.md), its figures and tables, into results/reproduce/;
# then the exact rigid-bearing check of the 8-DOF model. A run whose points partly failed
# (exit 1: recorded in its store) does not stop the others; bad input (exit 2) does.
REPRO := results/reproduce
SEED_STUDIES := sbg_backlash sbg_backlash_d3_1 sbg_misalignment spur_3dof_frequency \
	spur_3dof_backlash sbg_8dof_backlash checks/sbg_8dof_rigid checks/sbg_8dof_rigid_reduced \
	straight_bevel_frequency straight_bevel_frequency_derived straight_bevel_damping \
	sbg_bearings_force sbg_bearings_experiment

reproduce: $(STAMP) bytecode
	@mkdir -p $(REPRO)
	@for s in $(SEED_STUDIES); do \
		n=$$(basename $$s); echo "== $$s"; start=$$(date +%s); \
		$(GS) run configs/$$s.yaml --out $(REPRO)/$$n.h5 --overwrite -q $(if $(JOBS),-j $(JOBS)); \
		rc=$$?; [ $$rc -le 1 ] || exit $$rc; \
		$(GS) plot $(REPRO)/$$n.h5 --out-dir $(REPRO)/$$n >/dev/null || exit 1; \
		$(GS) table $(REPRO)/$$n.h5 > $(REPRO)/$$n.tables.md || exit 1; \
		echo "   exit $$rc, $$(( $$(date +%s) - start )) s; figures in $(REPRO)/$$n/"; \
	done
	$(PY) configs/checks/compare_lle.py $(REPRO)/sbg_8dof_rigid.h5 \
		$(REPRO)/sbg_8dof_rigid_reduced.h5 --tolerance 1e-3 --plot $(REPRO)/sbg_8dof_rigid_check.png

plots: $(STAMP) bytecode
	$(GS) plot

clean:
	rm -rf results/*.h5 results/*.partial results/*/ gearsweep/_kernels .pytest_cache \
		benchmarks/_build
	find . -name __pycache__ -type d -prune -not -path './.venv/*' -exec rm -rf {} +
