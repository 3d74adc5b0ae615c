# impactpb — the two commands of the README are `make demo` and `make test`.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: install test demo lint bench clean

# `pip install -e` builds the C++ step impactpb.sim._kernel (CMake + nanobind, 1-3 min);
# a failed build fails the install
$(STAMP): pyproject.toml CMakeLists.txt impactpb/sim/_kernel.cpp
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e ".[test,bench]"
	touch $(STAMP)

install: $(STAMP)

test: $(STAMP)
	bash scripts/ensure_chromium.sh
	$(PY) -m pytest -q

lint: $(STAMP)
	$(VENV)/bin/ruff check impactpb tests benchmarks
	$(VENV)/bin/mypy

demo: $(STAMP)
	$(VENV)/bin/impactpb run configs/paper_2link.yaml --out runs/paper_2link --html

bench: $(STAMP)
	$(PY) benchmarks/bench_sim.py

clean:
	rm -rf $(VENV) build runs .pytest_cache .mypy_cache .ruff_cache
