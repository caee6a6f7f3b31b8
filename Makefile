# Set-up is a real file target: .venv is (re)built when pyproject.toml changes.
PY := .venv/bin/python
VENV_STAMP := .venv/.installed

.PHONY: all test lint bench clean

all: report

$(VENV_STAMP): pyproject.toml
	python3 -m venv .venv
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[dev]'
	touch $(VENV_STAMP)

test: $(VENV_STAMP)
	$(PY) -m pytest -q -n 2

lint: $(VENV_STAMP)
	$(PY) -m ruff check tdesign pipelines tests
	$(PY) -m mypy

bench: $(VENV_STAMP)
	$(PY) pipelines/bench.py --out reports/bench.csv
	$(PY) pipelines/bench_sweep.py

clean:
	rm -rf .venv .pytest_cache .mypy_cache .ruff_cache build *.egg-info

# ---- report (pipelines/): real file targets, see `make report` ---------------------------------
