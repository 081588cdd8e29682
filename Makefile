# Two commands do all set-up on a machine that has only Python 3.11+:
#   make lab    start JupyterLab on the chapters
#   make test   every unit test and every notebook (what CI runs)
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
export NUMBA_CACHE_DIR := $(CURDIR)/.numba_cache
export MPLBACKEND := Agg

.PHONY: lab test unit notebooks bench execute clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

# Re-install only when the project's metadata changes.
$(STAMP): pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $@

# Jupyter refuses to run as root unless told; containers often are root.
ROOT_FLAG := $(if $(filter 0,$(shell id -u)),--allow-root,)

lab: $(STAMP)
	env -u MPLBACKEND $(BIN)/jupyter lab $(ROOT_FLAG) chapters/

test: unit notebooks

unit: $(STAMP)
	$(BIN)/python -m pytest -q tests

# Strict nbval: every stored text output must be reproduced; see tests/nbval_sanitize.cfg.
notebooks: $(STAMP)
	env -u MPLBACKEND $(BIN)/python -m pytest -q --nbval --nbval-sanitize-with tests/nbval_sanitize.cfg \
		-p no:cacheprovider chapters/

# Re-run every chapter from a fresh kernel and store its outputs (after a library change).
execute: $(STAMP)
	env -u MPLBACKEND $(BIN)/jupyter nbconvert --to notebook --execute --inplace \
		--ExecutePreprocessor.timeout=1200 chapters/*.ipynb

bench: $(STAMP)
	$(BIN)/python benchmarks/run.py

clean:
	rm -rf $(VENV) $(NUMBA_CACHE_DIR)
