# drumflow: each target is one or two commands a person could also type.
# `make demo` and `make test` install what is missing first (LIGGGHTS from
# Debian, then a virtual environment), and are safe to run again.

PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
CORES  ?= 2
SNAKEMAKE := $(BIN)/snakemake --cores $(CORES)
CONFIG ?= config/config.yaml
REPORT ?= results/report.html
CASE   ?= demo_h20_omega0.02

.PHONY: demo test test-fast test-packages smoke lint fmt report report-check slurm-test chromium bench liggghts install clean

# The default campaign (config/config.yaml), then its report.
demo: $(STAMP)
	$(SNAKEMAKE) --configfile config/config.yaml
	$(SNAKEMAKE) --configfile config/config.yaml --report results/report.html && echo "report: results/report.html"

# The tiny campaign the tests run end to end (about 1.5 minutes on 2 cores).
smoke: $(STAMP)
	$(SNAKEMAKE) --configfile config/smoke.yaml
	$(SNAKEMAKE) --configfile config/smoke.yaml --report results/report-smoke.html && echo "report: results/report-smoke.html"

# The report of the campaign in CONFIG (make report CONFIG=config/smoke.yaml REPORT=...).
report: $(STAMP)
	$(SNAKEMAKE) --configfile $(CONFIG) --report $(REPORT) && echo "report: $(REPORT)"

# Open the report in headless Chromium, click through it, keep screenshots in results/.
report-check: $(STAMP) chromium
	$(BIN)/python -m drumflow.report check $(REPORT) --case $(CASE) --screenshots results

# Debian's chromium and its WebDriver (built from the same source, so their versions match), for Selenium.
chromium:
	@command -v chromium >/dev/null 2>&1 && command -v chromedriver >/dev/null 2>&1 || { apt-get update && \
	    DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends chromium chromium-driver ; }

# What the tests need from Debian, with one apt-get update: LIGGGHTS and MPI, chromium and chromium-driver.
test-packages:
	@missing=; for c in liggghts mpirun chromium chromedriver; do command -v $$c >/dev/null 2>&1 || missing=$$c; done; \
	[ -z "$$missing" ] || { apt-get update && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
	    liggghts openmpi-bin chromium chromium-driver ; }

# The smoke campaign through snakemake --executor slurm on a one-node SLURM on localhost.
slurm-test: $(STAMP)
	$(BIN)/python -m pytest -m workflow tests/workflow/test_slurm.py -rs

# snakemake --lint may ask only for conda or containers (software comes from Debian and PyPI).
lint: $(STAMP)
	$(BIN)/python -m pytest -q tests/workflow/test_lint.py
	$(BIN)/snakefmt --check Snakefile workflow/

fmt: $(STAMP)
	$(BIN)/snakefmt Snakefile workflow/

# Two pytest-xdist workers by default; tests that share a DEM run or a campaign stay on one (tests/conftest.py).
# The twelve slowest steps are listed at the end, to keep the suite within its five minutes.
test: test-packages $(STAMP)
	$(BIN)/python -m pytest -n $(CORES) --dist loadgroup --no-loadscope-reorder --durations=12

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
