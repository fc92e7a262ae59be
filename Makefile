# Two entry points (see README): `make eval` sets up and runs the main job, `make test` the tests.
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
export MUJOCO_GL ?= egl

.PHONY: setup eval-setup eval test mutants docs clean

$(BIN)/activate:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip

setup: $(BIN)/activate
	$(BIN)/pip install -q -c constraints.txt -e '.[train,video,ray,dev,docs]'

# What `make eval` needs alone: the training extras (agents, plots) and the video's.
eval-setup: $(BIN)/activate
	$(BIN)/pip install -q -c constraints.txt -e '.[train,video]'

# The main job: the scripted EBVS controller on the default task, the paper's Table II.
EPISODES ?= 5
eval: eval-setup
	$(BIN)/ebvs-eval --policy ebvs --episodes $(EPISODES) --shape all --seed 0 \
		--out out/eval --video out/eval/episode.mp4 --plot out/eval/path.png --overwrite

test: setup
	$(BIN)/ruff check .
	$(BIN)/pytest -n 2 --dist loadgroup

# Mutation testing of the core modules (pyproject's [tool.mutmut]; not in CI, hours on 2 cores
# with every module: docs/testing.md runs one alone), then the score against the reviewed
# equivalent mutants of bench/mutants/.
mutants: setup
	$(BIN)/python bench/mutmut_layout.py run --max-children 2
	$(BIN)/python bench/mutation_score.py

# The documentation site (mkdocs.yml): the guide, a page per env id, the API reference.
docs: setup
	NO_MKDOCS_2_WARNING=1 $(BIN)/mkdocs build --strict --site-dir site

clean:
	rm -rf $(VENV) out mutants .pytest_cache .ruff_cache
