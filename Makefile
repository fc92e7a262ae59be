# Two entry points (see README): `make eval` sets up and runs the main job, `make test` the tests.
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
export MUJOCO_GL ?= egl

.PHONY: setup eval demo test lint bench clean

$(BIN)/activate:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip

setup: $(BIN)/activate
	$(BIN)/pip install -q -c constraints.txt -e '.[train,dev]'

eval: setup
	$(BIN)/ebvs-demo --out out/demo.mp4

test: setup
	$(BIN)/ruff check .
	$(BIN)/pytest -n 2 -m "not expensive"

bench: setup
	$(BIN)/python bench/run_all.py

clean:
	rm -rf $(VENV) out .pytest_cache .ruff_cache
