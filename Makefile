# Two commands: `make run` (the main job) and `make test` (the tests: fast ones and the
# doctests of percept/, slow ones excluded); `make test-all` adds the tests marked slow.
# Each creates or refreshes the virtual environment in .venv when pyproject.toml changes.
# MUJOCO_GL is chosen by `import percept` (percept/__init__.py), not here.
PYTHON ?= python3
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: run test test-all bench demo clean-venv

$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e '.[test]'
	touch $(STAMP)

run: $(STAMP)
	$(PY) eval.py

demo: $(STAMP)
	$(PY) -m percept.eval.demo

test: $(STAMP)
	$(PY) -m pytest -q

# -m "" lifts pyproject's default `-m 'not slow'`: everything, slow tests included.
test-all: $(STAMP)
	$(PY) -m pytest -q -m ""

bench: $(STAMP)
	$(PY) benchmarks/sim.py
	$(PY) benchmarks/eval.py
	$(PY) benchmarks/generate.py

clean-venv:
	rm -rf $(VENV)
