# Two commands for a fresh machine: `make demo` (set up, generate the example mug, grasp it) and
# `make test` (set up, run the test suite). Both create .venv on first use.
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
DEMO   ?= build/demo

.PHONY: setup demo test clean

$(BIN)/gbc: pyproject.toml constraints.txt
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -c constraints.txt -e '.[test]'
	@touch $(BIN)/gbc

setup: $(BIN)/gbc

demo: setup
	$(BIN)/gbc example mug -o $(DEMO)/mug.ply
	$(BIN)/gbc grasp $(DEMO)/mug.ply -o $(DEMO)
	@echo "results: $(DEMO)/grasp.json (contacts, verdict, timings) and $(DEMO)/segmentation.seg (one label per face)"

test: setup
	$(BIN)/python -m pytest -q

clean:
	rm -rf $(VENV) build .pytest_cache
