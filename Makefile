# Two commands do all the set-up on a fresh machine with Python 3.11 and pip:
#   make pareto   creates .venv on first use, installs mounttune, runs the main job
#   make test     creates .venv on first use, installs with the test extras, runs the suite
#   make docs     the documentation site (Sphinx, warnings as errors) in docs/_build/html
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed-$(shell cat pyproject.toml | cksum | cut -d' ' -f1)

DOCS_STAMP := $(VENV)/.docs-installed-$(shell cat pyproject.toml | cksum | cut -d' ' -f1)

.PHONY: pareto test docs bench clean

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

$(DOCS_STAMP): $(STAMP)
	$(BIN)/python -m pip install --quiet -e '.[test,docs]'
	rm -f $(VENV)/.docs-installed-*
	touch $(DOCS_STAMP)

# the API reference, a page per command and per study are generated and the examples executed at
# build time (docs/_ext/mounttune_pages.py); a warning, a broken cross-reference, a public member
# without a docstring or an example that fails stops the build
docs: $(DOCS_STAMP)
	rm -rf docs/generated
	$(BIN)/python -m sphinx -W --keep-going -n -q -b html docs docs/_build/html

# each benchmark prints JSON; the latest output is kept beside it (figures quoted in the README)
bench: $(STAMP)
	for b in rms pareto report figures simulate vehicle_rms vehicle_coherent semiactive workers optuna fit_mount robust startup studies; do $(BIN)/python benchmarks/bench_$$b.py --json > benchmarks/bench_$$b.json.tmp && mv benchmarks/bench_$$b.json.tmp benchmarks/bench_$$b.json && cat benchmarks/bench_$$b.json; done

clean:
	rm -rf $(VENV) build src/*.egg-info docs/_build docs/generated
