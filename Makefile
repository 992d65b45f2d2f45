# drumflow: each target is one or two commands a person could also type.
# `make demo` and `make test` install what is missing first (LIGGGHTS from
# Debian, then a virtual environment), and are safe to run again.

PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
CORES  ?= 2

.PHONY: demo test test-fast smoke lint fmt report bench liggghts install clean

demo: $(STAMP)
	$(BIN)/python -m dem_cases render dem_cases/scenes/default.yaml -o results/demo/default
	$(BIN)/python -m dem_cases run results/demo/default --np $(CORES)

test: $(STAMP)
	$(BIN)/python -m pytest

test-fast: $(STAMP)
	$(BIN)/python -m pytest -m "not dem and not workflow"

bench: $(STAMP)
	$(BIN)/python benchmarks/dem_throughput.py

install: $(STAMP)

liggghts:
	@command -v liggghts >/dev/null 2>&1 || { \
	    apt-get update && \
	    DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends liggghts openmpi-bin ; }

$(STAMP): pyproject.toml | liggghts
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[test]'
	touch $@

clean:
	rm -rf $(VENV) results .snakemake
