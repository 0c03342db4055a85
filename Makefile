# Two commands for a fresh machine: `make demo` (set up, generate the example mug, grasp it) and
# `make test` (set up, run the test suite). Both create .venv on first use.
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
DEMO   ?= build/demo

.PHONY: setup demo test test-fast lint lock clean

# Every dependency, transitive ones included, at the exact version of requirements.lock; GBC itself
# without dependency resolution, so nothing outside the lock can come in.
$(BIN)/gbc: pyproject.toml requirements.lock
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet -r requirements.lock
	$(BIN)/pip install --quiet --no-deps --no-build-isolation -e .
	@touch $(BIN)/gbc

# GBC's own modules compiled ahead: an editable install leaves that to the first import, which never
# happens where PYTHONDONTWRITEBYTECODE is set (this project's machines), and every command then
# compiles them again (0.1 s of each start-up). Up-to-date files are skipped.
setup: $(BIN)/gbc
	@$(BIN)/python -m compileall -q gbc_framework plugins

demo: setup
	$(BIN)/gbc example mug -o $(DEMO)/mug.ply
	$(BIN)/gbc grasp $(DEMO)/mug.ply -o $(DEMO)
	@echo "results: $(DEMO)/grasp.json (contacts, verdict, timings) and $(DEMO)/segmentation.seg (one label per face)"

test: setup
	$(BIN)/python -m pytest -q -n auto --dist loadfile

# The suite without the tests marked slow (full trainings, the documented commands, long runs): CI runs `make test`.
test-fast: setup
	$(BIN)/python -m pytest -q -n auto --dist loadfile -m "not slow"

# ruff's lint rules and formatting (pyproject.toml); tests/test_lint.py checks the same in the suite.
lint: setup
	$(BIN)/ruff check . && $(BIN)/ruff format --check .

# Regenerate requirements.lock from pyproject.toml's ranges and constraints.txt (after changing either).
lock:
	$(PYTHON) -m venv build/lock-venv
	build/lock-venv/bin/pip install --quiet 'pip-tools==7.7.0'
	build/lock-venv/bin/pip-compile --quiet --strip-extras --no-emit-index-url --no-emit-find-links --allow-unsafe --all-build-deps \
	    --extra test --extra dask --extra allegro --extra pointcloud --extra physics --constraint constraints.txt \
	    --output-file requirements.lock pyproject.toml

clean:
	rm -rf $(VENV) build .pytest_cache
