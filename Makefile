# Two commands for a new user: `make book` and `make test` (see README.md); `make check` while working.
# Every target is .PHONY: `book/` is a folder, and without .PHONY `make book` would do nothing.
.PHONY: all venv browser book pdf lab check test data bench clean

PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
# labkit compiled to bytecode once (as pip compiles an installed package), not in every process where
# the environment sets PYTHONDONTWRITEBYTECODE; and pytest keeping its assertion-rewritten test modules
# (__pycache__ folders, ignored by git): otherwise each of its workers would rewrite every test module
# at every run (half of the collection's time). labkit is compiled before the tests, so that no test
# sees a new file appear in the package while it runs.
COMPILE := $(PY) -m compileall -q labkit book/_ext
PYTEST  := PYTHONDONTWRITEBYTECODE= $(PY) -m pytest

all: book

# The project environment: created once, reinstalled when pyproject.toml changes. pip's output
# goes to $(VENV)/install.log, shown only when the installation fails.
INSTALL_LOG := $(VENV)/install.log
venv: $(STAMP)
$(STAMP): pyproject.toml
	@echo "Installing the project and its packages into $(VENV) (about a minute; log: $(INSTALL_LOG)) ..."
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	@{ $(PY) -m pip install --upgrade pip && $(PY) -m pip install -e '.[book,test]'; } > $(INSTALL_LOG) 2>&1 \
	  || { tail -n 25 $(INSTALL_LOG); echo "The installation failed: the whole log is $(INSTALL_LOG)"; exit 1; }
	@$(COMPILE)
	@touch $(STAMP)

# The system programs the page checks and the hand-in need: Debian's Chromium (driven by Playwright
# through its executable path: no browser download) and poppler-utils (pdftotext, pdffonts, pdfinfo,
# which read the printed report back). Installed with apt-get when one is missing (as root, else
# through sudo); where neither can install, make stops with the command to run.
SYSTEM_PACKAGES := chromium poppler-utils
browser:
	@if ! command -v chromium >/dev/null 2>&1 || ! command -v pdftotext >/dev/null 2>&1; then \
	  if [ "$$(id -u)" = 0 ]; then sudo=; elif command -v sudo >/dev/null 2>&1; then sudo=sudo; else \
	    echo "make test needs Chromium and poppler-utils: run apt-get install -y $(SYSTEM_PACKAGES) as root"; exit 2; fi; \
	  echo "Installing $(SYSTEM_PACKAGES) with apt-get (once; about a minute) ..."; \
	  log=$$(mktemp); { $$sudo apt-get update -qq && DEBIAN_FRONTEND=noninteractive \
	    $$sudo apt-get install -y -qq $(SYSTEM_PACKAGES); } >$$log 2>&1 \
	    || { tail -n 15 $$log; echo "apt-get could not install $(SYSTEM_PACKAGES) (log: $$log)"; exit 2; }; \
	fi

# The lab the book is built from ($LABKIT_CONFIG, else the shipped one) and the chapters, checked
# before anything is built (python -m labkit.tools.preflight): a mistake stops make with one line naming
# the lab file and the key or file (or the chapter and the value), and status 2, in a few seconds.
# It runs as the recipe is expanded ($(shell)) and stops with $(error), so that its line is the last
# of the output: a failed recipe line would be followed by make's own "*** [Makefile:NN: book] Error 2".
# Its warnings (one line each, on stderr) are shown and do not stop the build.
# ($(call) hands the line over as it is: no $ or # in it is read by make.)
check_lab = $(call stop_on_mistake,$(shell $(PY) -m labkit.tools.preflight --make))
stop_on_mistake = $(if $(filter-out 0,$(.SHELLSTATUS)),$\
	$(error $(or $1,python -m labkit.tools.preflight failed with status $(.SHELLSTATUS) (see above))))

# Build the HTML when anything it is built from changed (the lab file and the files it names, the
# chapters, _config.yml, _toc.yml, book/_ext, labkit: content hashes, recorded in
# _build/html/_labkit_build.json), executing the notebooks JOBS at a time (default: twice the cores,
# book/_ext/build.py says why) in warm kernels (only the
# chapters that changed, when nothing else did); nothing changed, nothing runs. Any warning fails
# the build. The build goes to _build/next and replaces _build/html only when it succeeded: a
# failed build keeps the last good book, and its logs go to _build/reports.
book: $(STAMP)
	@$(check_lab)
	@$(PY) book/_ext/build.py $(if $(JOBS),--jobs $(JOBS)) . --builder html -n -W --keep-going

# The hand-in: the report page of the built book, printed offline by Chromium as one PDF,
# _build/pdf/report.pdf. It prints the book that `make book` built (from the lab file the build
# records) and says which lab that is; it stops with one line (as `make book` does, through
# $(error)) when the book is out of date against that lab or the files it names, or when the lab
# file's [student] table has no name or student_number. DRAFT=1 prints a draft without them, marked
# as such on every page; PAPER=letter prints on US Letter; APPENDIX=1 adds the workbook's chapters
# after the report, in the same file.
PAPER ?= a4
handin_args = --html _build/html $(if $(filter 1 yes true,$(DRAFT)),--draft)
pdf: browser $(STAMP)
	@$(call stop_on_mistake,$(shell $(PY) -m labkit.tools.handin --check $(handin_args)))
	@$(PY) -m labkit.tools.handin $(handin_args) --out _build/pdf/report.pdf --paper $(PAPER) \
		$(if $(filter 1 yes true,$(APPENDIX)),--appendix)

# JupyterLab in the project environment (with jupyterlab-myst, so the chapters' MyST shows as
# in the book), for students who edit the notebooks.
lab: $(STAMP)
	$(VENV)/bin/jupyter lab book/

# The fast suite: every test but those marked `book` (executing notebooks, opening the built book
# in a browser, installing the package, compiling the rig into an empty cache); no book build, and
# without nbmake's plugin (whose import alone takes a second); the property tests draw a quarter of
# their examples (tests/draws.py: make test draws them all). About 12 s on two cores (worksteal:
# the few slow tests, which start processes, do not end up queued behind each other on one worker).
check: $(STAMP)
	@$(COMPILE)
	LABKIT_QUICK_PROPERTIES=1 $(PYTEST) -n 2 --dist worksteal -p no:nbmake -m "not book" tests

# The whole suite: unit, property, real-data and nbmake tests, the checks of the built pages in
# Chromium and of the chapters in JupyterLab (every chapter for the shipped lab; for another student's,
# those whose shown cells depend on the lab's case). The book is built first (when anything it is built from changed) so that the page checks read this very tree;
# tests that share a build or a JupyterLab run stay on one worker (--dist loadgroup), the longest
# groups first (tests/conftest.py: FIRST_GROUPS; --no-loadscope-reorder keeps that order rather than
# ordering the groups by their count of tests).
test: browser book
	@$(COMPILE)
	$(PYTEST) -n 2 --dist loadgroup --no-loadscope-reorder --nbmake tests book

# Regenerate the shipped data files from the virtual rig (byte-identical for the same parameters).
data: $(STAMP)
	$(VENV)/bin/labkit rig make-data --out data

# Speed measurements (not timed tests).
bench: $(STAMP)
	@$(check_lab)
	$(PY) benchmarks/bench_rig.py
	$(PY) benchmarks/bench_book.py
	$(PY) benchmarks/bench_explore.py
	$(PY) benchmarks/bench_cli.py
	$(PY) benchmarks/bench_suite.py
	$(PY) benchmarks/bench_jupyterlab.py
	$(PY) benchmarks/bench_class_check.py

clean:
	rm -rf _build
