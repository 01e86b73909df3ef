PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: run test test-slow lint clean fmus

FMU_DIR := build/fmus
FMU_STAMP := $(FMU_DIR)/.built
FMU_SOURCES := $(shell find fmus plant motor controller -name '*.py' -o -name '*.txt' -o -name '*.c' 2>/dev/null)

$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[test]'
	touch $(STAMP)

# the FMUs: rebuilt when their sources change (fmus.build skips the work if their hashes still match)
$(FMU_STAMP): $(STAMP) $(FMU_SOURCES)
	$(PY) -m fmus.build --if-stale --out $(FMU_DIR)
	touch $@

fmus: $(FMU_STAMP)

# the batch engine, compiled by numba into its cache (recompiled when a module compiled into it changes)
BATCH_STAMP := build/.batch-compiled
BATCH_SOURCES := $(wildcard plant/*.py controller/*.py motor/*.py) orchestrator/batch.py orchestrator/engine.py orchestrator/criterion.py
$(BATCH_STAMP): $(STAMP) $(BATCH_SOURCES)
	mkdir -p build
	$(PY) -m orchestrator.batch
	touch $@

run: $(STAMP) $(FMU_STAMP)
	$(VENV)/bin/acrobike run default --plot --out results

test: $(STAMP) $(FMU_STAMP) $(BATCH_STAMP)
	$(PY) -m pytest -q

# ruff: pyflakes, pycodestyle, bugbear and numpydoc docstring rules (pyproject.toml)
lint: $(STAMP)
	$(VENV)/bin/ruff check .

test-slow: $(STAMP) $(BATCH_STAMP)
	$(PY) -m pytest -q -m slow

clean:
	rm -rf $(VENV) build results

.PHONY: references
references: $(STAMP)
	$(PY) -m orchestrator.references

.PHONY: report
report: $(STAMP)
	$(VENV)/bin/acrobike report

.PHONY: bench bench-sweep bench-optimize
bench: $(STAMP) $(FMU_STAMP)
	$(PY) -m orchestrator.bench

bench-sweep: $(STAMP) $(FMU_STAMP) $(BATCH_STAMP)
	$(PY) -m orchestrator.bench_sweep

bench-optimize: $(STAMP)
	$(PY) -m orchestrator.bench_optimize
