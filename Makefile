# arcsec: `make report` runs every study and writes out/report.html and out/report.pdf;
# `make test` runs the test suite. Both create .venv on first use.
PYTHON ?= python3.11
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: report test test-slow test-browser bench lint clean

$(STAMP): pyproject.toml
	@command -v $(PYTHON) >/dev/null 2>&1 || { echo "need $(PYTHON) on PATH (or make PYTHON=python3)"; exit 1; }
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[dev]'
	touch $(STAMP)

report: $(STAMP)
	$(BIN)/arcsec report --out out

test: $(STAMP)
	OPENBLAS_NUM_THREADS=1 $(BIN)/python -m pytest -q -n 2 --dist worksteal -m "not slow" --durations=15

test-slow: $(STAMP)
	OPENBLAS_NUM_THREADS=1 $(BIN)/python -m pytest -q -n 2 --dist worksteal -m slow

# The rendered report in poppler and headless Chromium (studies come from their own result
# cache, a folder beside pytest's temporary directories that later runs reuse).
test-browser: $(STAMP)
	command -v chromium >/dev/null 2>&1 && command -v pdftotext >/dev/null 2>&1 || \
	  (apt-get update -qq && apt-get install -y -qq chromium poppler-utils)
	ARCSEC_BROWSER_TESTS=1 $(BIN)/python -m pytest -q tests/test_report_browser.py

bench: $(STAMP)
	OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 $(BIN)/python benchmarks/run.py

lint: $(STAMP)
	$(BIN)/ruff check .

clean:
	rm -rf out .pytest_cache .ruff_cache
