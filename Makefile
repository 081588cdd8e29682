# Two commands do all set-up on a machine that has only Python 3.11+:
#   make lab    start JupyterLab on your working copy of the chapters and exercises (work/)
#   make test   every unit test and every notebook, then lint (what CI runs)
# Also: make reset-work (fresh copies, your edits backed up), make author (the tested originals),
# make exercises (exercises/ from solutions/), make bench [RECORD=1], make execute, make format,
# make site (the course as an offline web site in _build/site/).
#
# Versions: the install uses constraints.txt, the exact versions of the packages the stored
# notebook outputs and the kernels' results were produced and tested with. `make constraints`
# rewrites it deliberately from a fresh resolve (the newest versions pyproject.toml allows); then
# run `make test` (which re-installs) and, if notebook outputs changed, `make execute`.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
# Compiled kernels are cached under .numba_cache/ (rlbook/fast/__init__.py), the folder rlbook picks by
# itself when run from this checkout: make, the rlbook command and the notebooks share one cache.
export NUMBA_CACHE_DIR := $(CURDIR)/.numba_cache
# Bit-identical exp in both backends: numba must call the C library's, not Intel's SVML (rlbook/scale.py).
export NUMBA_DISABLE_INTEL_SVML := 1
export MPLBACKEND := Agg

# What lint and format look at (notebooks are excluded in pyproject.toml's [tool.ruff]).
LINTED := rlbook tests benchmarks site
# The site's side (make site): Sphinx, myst-nb, the book theme and what they pull in.
SITE_PINNED := sphinx docutils myst-nb myst-parser markdown-it-py mdit-py-plugins mdurl jupyter-cache sqlalchemy tabulate \
	sphinx-book-theme pydata-sphinx-theme accessible-pygments alabaster imagesize roman-numerals snowballstemmer \
	sphinxcontrib-applehelp sphinxcontrib-devhelp sphinxcontrib-htmlhelp sphinxcontrib-jsmath sphinxcontrib-qthelp \
	sphinxcontrib-serializinghtml
# The packages constraints.txt pins: everything that changes results, outputs or the tooling.
PINNED := numpy numba llvmlite matplotlib ipywidgets ipympl jupyterlab nbval nbconvert ipykernel pytest pytest-timeout pytest-xdist tqdm scipy ruff selenium gymnasium hypothesis dask distributed \
	$(SITE_PINNED)

.PHONY: lab author reset-work warm test unit sigint notebooks lint format bench ablation execute exercises constraints clean browser bundle site

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

# Re-install only when the project's metadata or the pinned versions change.
$(STAMP): pyproject.toml constraints.txt | $(BIN)/python
	$(BIN)/python -m pip install --quiet -c constraints.txt -e '.[test]'
	touch $@

# Jupyter refuses to run as root unless told; containers often are root.
ROOT_FLAG := $(if $(filter 0,$(shell id -u)),--allow-root,)

# A student's work never dirties the course: `make lab` opens copies of
# chapters/ and exercises/ in work/ (git-ignored), made once; `make reset-work` moves the current
# copies to work-backups/<date-time>/ (never deleted) and makes fresh ones; `make author` opens the
# tested originals.
WORK := work

$(WORK)/.copied:
	mkdir -p $(WORK)
	cp -R chapters exercises $(WORK)/
	touch $@

warm: $(STAMP)
	@$(BIN)/python -m rlbook.warmup

lab: $(STAMP) $(WORK)/.copied warm
	env -u MPLBACKEND $(BIN)/jupyter lab $(ROOT_FLAG) $(WORK)/

author: $(STAMP) warm
	env -u MPLBACKEND $(BIN)/jupyter lab $(ROOT_FLAG) chapters/

reset-work:
	@if [ -d $(WORK) ]; then \
		backup=work-backups/$$(date +%Y-%m-%d_%H%M%S); mkdir -p work-backups; mv $(WORK) $$backup; \
		echo "your previous working copy is kept in $$backup"; fi
	$(MAKE) --no-print-directory $(WORK)/.copied

# Lint runs last, so a style error never hides a test result.
test: unit sigint notebooks lint

# The stop tests once more as `nohup make test &` starts them: with SIGINT ignored from the start
# (the tests must set the child's handler themselves, and still stop within a second).
sigint: $(STAMP)
	sh -c "trap '' INT; exec nohup $(BIN)/python -m pytest -q -p no:xdist tests/test_stopping.py tests/test_sweep.py -k 'sigint or ctrl'" </dev/null

# The tests run on up to 4 worker processes (pytest-xdist), one per core: most of a cold run is numba
# compiling kernels, one core each. tests/conftest.py keeps each module on one worker, but for the
# compile-bound ones. TEST_JOBS=1 runs them in this process.
TEST_JOBS ?= $(shell n=$$(nproc 2>/dev/null || echo 2); [ $$n -gt 4 ] && n=4; echo $$n)
XDIST = $(if $(filter 1,$(TEST_JOBS)),-p no:xdist,-n $(TEST_JOBS) --dist loadgroup)

unit: $(STAMP)
	$(BIN)/python -m pytest -q $(XDIST) tests

# Debian's Chromium and its driver, for tests/test_browser.py (part of `make unit`): installed with
# apt (sudo when not root) only when missing; the test itself never downloads anything. Without
# them the browser test is skipped with a message (under CI=true it fails instead).
browser:
	@if [ -x /usr/bin/chromium ] && [ -x /usr/bin/chromedriver ]; then \
		echo "browser: /usr/bin/chromium and /usr/bin/chromedriver are installed"; \
	elif ! command -v apt-get >/dev/null; then \
		echo "browser: no apt-get here; install Chromium and a matching chromedriver at /usr/bin yourself" >&2; exit 1; \
	else \
		sudo=""; if [ "$$(id -u)" != 0 ]; then \
			command -v sudo >/dev/null || { echo "browser: run as root, or install sudo" >&2; exit 1; }; sudo=sudo; fi; \
		$$sudo apt-get update && $$sudo env DEBIAN_FRONTEND=noninteractive apt-get install -y chromium chromium-driver; \
	fi

# Strict nbval: every stored text output must be reproduced; see tests/nbval_sanitize.cfg. The
# notebooks too are spread over TEST_JOBS workers, each notebook on one (nbval needs --dist loadscope).
NBXDIST = $(if $(filter 1,$(TEST_JOBS)),-p no:xdist,-n $(TEST_JOBS) --dist loadscope)
notebooks: $(STAMP)
	env -u MPLBACKEND $(BIN)/python -m pytest -q $(NBXDIST) --nbval --nbval-sanitize-with tests/nbval_sanitize.cfg \
		-p no:cacheprovider chapters/ solutions/ replication/

# The exercises are generated from the solutions (solution blocks become stubs), so they cannot
# drift apart; tests/test_check.py fails if exercises/ is not what this writes.
exercises: $(STAMP)
	$(BIN)/python -m rlbook.check strip solutions exercises

# A zip for students: chapters/, exercises/, the rlbook wheel (built by pip wheel), a requirements.txt
# that installs it from the zip and a README for students; never solutions/ nor grading/ (see
# docs/teachers.md). Run `make exercises` first if the solutions changed.
bundle: $(STAMP)
	$(BIN)/rlbook bundle rlbook-course.zip

# The course as a web site that needs no network: the committed notebooks with their stored outputs,
# never executed (Sphinx + myst-nb, site/conf.py), and the browser scripts (widgets, MathJax) as local
# copies installed from the npm registry by package.json/package-lock.json into node_modules/
# (git-ignored). Open _build/site/index.html; tests/test_site.py checks it in Chromium.
node_modules/.installed: package.json package-lock.json
	npm ci --no-audit --no-fund --ignore-scripts
	touch $@

site: $(STAMP) node_modules/.installed
	$(BIN)/python site/build.py _build/site

# Both checks always run; the target fails if either finds something.
lint: $(STAMP)
	@status=0; \
	$(BIN)/ruff check $(LINTED) || status=1; \
	$(BIN)/ruff format --check $(LINTED) || status=1; \
	exit $$status

# Rewrites files: fixes what ruff can fix by itself, then formats.
format: $(STAMP)
	$(BIN)/ruff check --fix $(LINTED)
	$(BIN)/ruff format $(LINTED)

# Re-run every chapter and solution from a fresh kernel and store its outputs (after a library
# change). RLBOOK_PROGRESS=0: no progress bar lands in a stored notebook.
execute: $(STAMP)
	env -u MPLBACKEND RLBOOK_PROGRESS=0 $(BIN)/jupyter nbconvert --to notebook --execute --inplace \
		--ExecutePreprocessor.timeout=1200 chapters/*.ipynb solutions/*.ipynb replication/*.ipynb

# Writes work/BENCHMARKS.md; `make bench RECORD=1` updates the tracked BENCHMARKS.md instead.
ablation: $(STAMP)
	$(BIN)/python benchmarks/ablation.py $(if $(RECORD),--record,)

bench: $(STAMP)
	$(BIN)/python benchmarks/run.py $(if $(RECORD),--record,)

# Resolve '.[test]' afresh, as into an empty environment (nothing is installed), and pin $(PINNED).
constraints: | $(BIN)/python
	$(BIN)/python -m pip install --quiet --dry-run --ignore-installed --report $(VENV)/resolve.json '.[test]'
	$(BIN)/python -c 'import json, sys; \
		got = {p["metadata"]["name"].lower().replace("_", "-"): p["metadata"]["version"] \
		       for p in json.load(open(sys.argv[1]))["install"]}; \
		print("# The exact versions the stored notebook outputs and kernel results are tested with."); \
		print("# Used by the Makefile install (pip -c). Refresh deliberately: make constraints."); \
		print("\n".join(f"{n}=={got[n]}" for n in sorted(sys.argv[2:])))' \
		$(VENV)/resolve.json $(PINNED) > constraints.txt.new
	mv constraints.txt.new constraints.txt
	rm -f $(VENV)/resolve.json

# Removes the venv and every compiled kernel: all hashed cache folders, the checkout's
# (.numba_cache/) and the per-user one an installed wheel uses (~/.cache/rlbook-numba).
clean:
	rm -rf $(VENV) $(NUMBA_CACHE_DIR) "$${XDG_CACHE_HOME:-$$HOME/.cache}/rlbook-numba"
# (clean never touches work/ or work-backups/: they hold a student's notebooks.)
