# Two commands for a new user: `make book` and `make test` (see README.md); `make check` while working.
# Every target is .PHONY: `book/` is a folder, and without .PHONY `make book` would do nothing.
.PHONY: all venv book lab check test data bench clean

PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

all: book

# The project environment: created once, reinstalled when pyproject.toml changes.
venv: $(STAMP)
$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[book,test]'
	touch $(STAMP)

# Build the HTML from clean, executing every notebook once (JOBS chapters at a time); any
# warning fails the build.
JOBS ?= $(shell nproc 2>/dev/null || echo 2)
book: $(STAMP)
	rm -rf _build
	$(PY) book/_ext/build.py --jobs $(JOBS) . --builder html -n -W --keep-going

# JupyterLab in the project environment (with jupyterlab-myst, so the chapters' MyST shows as
# in the book), for students who edit the notebooks.
lab: $(STAMP)
	$(VENV)/bin/jupyter lab book/

# The fast suite: every test but those marked `book` (executing notebooks, opening the built book
# in a browser); no book build. Under 30 s on two cores (worksteal: the few slow tests, which start
# processes, do not end up queued behind each other on one worker).
check: $(STAMP)
	$(PY) -m pytest -n 2 --dist worksteal -m "not book" tests

# The whole suite: unit, property, real-data and nbmake tests, the checks of the built pages in
# Chromium and of every chapter in JupyterLab, for the shipped lab and another student's. The
# book is built first (from clean) so that the page checks read this very tree; tests that
# share a build or a JupyterLab run stay on one worker (--dist loadgroup).
test: book
	$(PY) -m pytest -n 2 --dist loadgroup --nbmake tests book

# Regenerate the shipped data files from the virtual rig (byte-identical for the same parameters).
data: $(STAMP)
	$(VENV)/bin/labkit rig make-data --out data

# Speed measurements (not timed tests).
bench: $(STAMP)
	$(PY) benchmarks/bench_rig.py
	$(PY) benchmarks/bench_book.py
	$(PY) benchmarks/bench_explore.py

clean:
	rm -rf _build
