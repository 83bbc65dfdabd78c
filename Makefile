# Two commands: `make tour` (set up, run the main job) and `make test` (set up, run the tests).
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin

.PHONY: tour test bench bench-anchors clean

$(BIN)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q -e ".[test]"
	touch $@

tour: $(BIN)/.installed
	MPLBACKEND=Agg $(BIN)/hoverlab tour

test: $(BIN)/.installed
	MPLBACKEND=Agg $(BIN)/python -m pytest -q -rs

bench: $(BIN)/.installed
	OPENBLAS_NUM_THREADS=1 $(BIN)/python benchmarks/run_all.py

# hoverlab against crazyflow (JAX) and CartPole-v1; installs crazyflow once into benchmarks/.anchors-venv/
bench-anchors: $(BIN)/.installed
	OPENBLAS_NUM_THREADS=1 $(BIN)/python benchmarks/bench_anchors.py

clean:
	rm -rf $(VENV) hoverlab-out
