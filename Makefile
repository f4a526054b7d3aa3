# Two commands do all the set-up on a fresh machine with Python 3.11 and pip:
#   make pareto   creates .venv on first use, installs mounttune, runs the main job
#   make test     creates .venv on first use, installs with the test extras, runs the suite
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed-$(shell cat pyproject.toml | cksum | cut -d' ' -f1)

.PHONY: pareto test bench clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(STAMP): $(BIN)/python pyproject.toml
	$(BIN)/python -m pip install --quiet -e '.[test]'
	rm -f $(VENV)/.installed-*
	touch $(STAMP)

pareto: $(STAMP)
	$(BIN)/mounttune pareto

test: $(STAMP)
	$(BIN)/python -m mypy src/mounttune
	$(BIN)/python -m pytest -q -n auto --dist loadfile

# each benchmark prints JSON; the latest output is kept beside it (figures quoted in the README)
bench: $(STAMP)
	for b in rms pareto report figures simulate vehicle_rms vehicle_coherent semiactive workers optuna fit_mount robust startup studies; do $(BIN)/python benchmarks/bench_$$b.py --json > benchmarks/bench_$$b.json.tmp && mv benchmarks/bench_$$b.json.tmp benchmarks/bench_$$b.json && cat benchmarks/bench_$$b.json; done

clean:
	rm -rf $(VENV) build src/*.egg-info
