# RoBoSTAR: the two commands of the README, plus their shared setup step.
#   make demo   - run the product on the embedded default model (bootstraps .venv first)
#   make test   - lint, format check and the whole test suite (bootstraps .venv first)
#   make test-fast - the edit loop: lint and every test not marked slow (CI runs `make test`)
PY := .venv/bin/python
PYTHON_BOOTSTRAP ?= python3

.PHONY: setup demo test test-fast lint

setup:
	$(PYTHON_BOOTSTRAP) scripts/setup_env.py

demo: setup
	$(PY) scripts/demo.py $(ARGS)

lint: setup
	$(PY) -m ruff check src tests scripts
	$(PY) -m ruff format --check src tests scripts

test: lint
	$(PY) -m pytest -q $(PYTEST_ARGS)

test-fast: lint
	$(PY) -m pytest -q -m "not slow" $(PYTEST_ARGS)
