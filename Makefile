PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
# two install stamps: the package and what running needs (`make run`), and the tests' extras on top (`make test`)
STAMP := $(VENV)/.installed-run
TEST_STAMP := $(VENV)/.installed-test

.PHONY: run test test-slow test-all lint clean fmus fmusim

FMU_DIR := build/fmus
FMU_STAMP := $(FMU_DIR)/.built
FMU_SOURCES := $(shell find fmus plant motor controller -name '*.py' -o -name '*.txt' -o -name '*.c' 2>/dev/null)

$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e .
	touch $(STAMP)

# pytest, pytest-xdist, libcosimpy, python-control, wheel and ruff (pyproject.toml's `test` extra)
$(TEST_STAMP): $(STAMP)
	$(PY) -m pip install --quiet -e '.[test]'
	touch $(TEST_STAMP)

# the FMUs: rebuilt when their sources change (fmus.build skips the work if their hashes still match)
$(FMU_STAMP): $(STAMP) $(FMU_SOURCES)
	$(PY) -m fmus.build --if-stale --out $(FMU_DIR)
	touch $@

fmus: $(FMU_STAMP)

# the batch engine, compiled by numba into its cache (recompiled when a module compiled into it changes)
BATCH_STAMP := build/.batch-compiled
BATCH_SOURCES := $(wildcard plant/*.py controller/*.py motor/*.py) orchestrator/engines/batch.py orchestrator/engines/jit.py orchestrator/evaluation/criterion.py
$(BATCH_STAMP): $(STAMP) $(BATCH_SOURCES)
	mkdir -p build
	$(PY) -m orchestrator.engines.batch
	touch $@

run: $(STAMP) $(FMU_STAMP)
	$(VENV)/bin/acrobike run default --plot --out results

# fmusim, the Reference-FMUs' C host (tests/hosts/fmusim, v0.0.39), for tests/test_fmusim.py. Its build
# needs the libxml2, minizip and zlib headers: installed here with apt-get when missing and run as root.
FMUSIM := build/fmusim/fmusim
FMUSIM_SRC := tests/hosts/fmusim
FMUSIM_DEBS := libxml2-dev libminizip-dev zlib1g-dev
FMUSIM_HEADERS := /usr/include/libxml2/libxml/parser.h /usr/include/minizip/unzip.h /usr/include/zlib.h
$(FMUSIM): $(shell find $(FMUSIM_SRC) -type f 2>/dev/null)
	@missing=""; for h in $(FMUSIM_HEADERS); do test -f $$h || missing=1; done; \
	if [ -n "$$missing" ]; then \
	  if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null; then \
	    echo "installing $(FMUSIM_DEBS) for fmusim"; \
	    DEBIAN_FRONTEND=noninteractive apt-get install -y -q $(FMUSIM_DEBS) >/dev/null || \
	      { apt-get update -q >/dev/null && DEBIAN_FRONTEND=noninteractive apt-get install -y -q $(FMUSIM_DEBS) >/dev/null; }; \
	  else \
	    echo "fmusim needs the headers of $(FMUSIM_DEBS): apt-get install -y $(FMUSIM_DEBS) (as root)" >&2; exit 1; \
	  fi; \
	fi
	mkdir -p build/fmusim
	sh $(FMUSIM_SRC)/build.sh build/fmusim 2>build/fmusim/build.log || { cat build/fmusim/build.log >&2; exit 1; }

fmusim: $(FMUSIM)

# pytest and the Python children the tests start (CLI runs, hosts, isolated runs, Dask workers) cache their
# bytecode in __pycache__ (gitignored; the FMU build and its hashes leave it out) even where the environment
# sets PYTHONDONTWRITEBYTECODE: else each of them compiles the project and the test modules from source again
PYTEST := env -u PYTHONDONTWRITEBYTECODE $(PY) -m pytest

test: $(TEST_STAMP) $(FMU_STAMP) $(BATCH_STAMP) $(FMUSIM)
	$(PYTEST) -q

# ruff: pyflakes, pycodestyle, bugbear and numpydoc docstring rules (pyproject.toml)
lint: $(TEST_STAMP)
	$(VENV)/bin/ruff check .

test-slow: $(TEST_STAMP) $(BATCH_STAMP) $(FMUSIM)
	$(PYTEST) -q -m slow

# the fast and the slow tests in one run
test-all: $(TEST_STAMP) $(FMU_STAMP) $(BATCH_STAMP) $(FMUSIM)
	$(PYTEST) -q -m 'slow or not slow'

clean:
	rm -rf $(VENV) build results

.PHONY: references
references: $(STAMP)
	$(PY) -m orchestrator.studies.references

.PHONY: report
report: $(STAMP)
	$(VENV)/bin/acrobike report

.PHONY: bench bench-sweep bench-optimize
bench: $(TEST_STAMP) $(FMU_STAMP)
	$(PY) -m orchestrator.studies.bench

bench-sweep: $(STAMP) $(FMU_STAMP) $(BATCH_STAMP)
	$(PY) -m orchestrator.studies.bench_sweep

bench-optimize: $(STAMP)
	$(PY) -m orchestrator.studies.bench_optimize

# the robustness benchmark's leaderboard of the built-in strategies: docs/benchmark.md from docs/benchmark.in.md
.PHONY: benchmark
benchmark: $(STAMP) $(BATCH_STAMP)
	$(PY) -m orchestrator.studies.benchmark
