# One-command set-up, book, tests. See README.md (Quick start).
SHELL := /bin/bash
.SHELLFLAGS := -eo pipefail -c
.DEFAULT_GOAL := help

PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
PY     := $(BIN)/python
STAMP  := $(VENV)/.installed
NB_TMP := $(CURDIR)/_build/nbval
LAB_SETTINGS := $(VENV)/share/jupyter/lab/settings

# Under test: shrunken experiments, headless plots, one BLAS thread.
TEST_ENV := LECTURE_LIB_FAST=1 MPLBACKEND=Agg OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 \
            MKL_NUM_THREADS=1 NUMBA_NUM_THREADS=1 PYTHONHASHSEED=0
# The website is always built at full size. MPLBACKEND stays unset here: under
# Agg the kernel would not use its inline backend and the pages would lose their figures.
BOOK_ENV := env -u LECTURE_LIB_FAST -u MPLBACKEND OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 \
            MKL_NUM_THREADS=1 PYTHONHASHSEED=0

# The other floating-point kernels of `make portable` (expanded when its recipe runs, after
# the install).
FLOAT_ENV = $(shell $(PY) scripts/float_kernels.py)

# JupyterLab refuses to start as root (containers, CI machines) unless told to.
LAB_ROOT := $(if $(filter 0,$(shell id -u)),--allow-root,)

.PHONY: help install book pdf test lab lint format unit nbval portable site bench exercises clean

help:
	@echo "make install    create .venv with the pinned packages (every target below does this first)"
	@echo "make book       build the website into _build/html (executes every chapter)"
	@echo "make pdf        the whole book as one PDF, _build/html/_downloads/imitation-learning-book.pdf"
	@echo "make test       lint + unit + nbval + portable + book + site: everything CI runs"
	@echo "make lint       ruff on the library, tests, scripts, and the chapters' code cells (80 columns)"
	@echo "make format     ruff-format all of those, the chapters' code cells included"
	@echo "make unit       unit and property tests (tests/, without the browser test)"
	@echo "make nbval      run every chapter as a test, in fast mode"
	@echo "make portable   unit tests and chapters again under other floating-point kernels"
	@echo "make site       open every page of _build/html in headless Chromium (after make book)"
	@echo "make lab        open JupyterLab on the chapters"
	@echo "make bench      run the speed and accuracy benchmarks"
	@echo "make exercises  student copies of the chapters (solutions removed) in _build/exercises"
	@echo "make clean      remove _build (keeps .venv)"

$(STAMP): requirements.txt pyproject.toml
	@$(PYTHON) -c 'import sys; v = sys.version_info; sys.exit(0 if v >= (3, 11) else "Python 3.11 or newer is needed, found " + sys.version.split()[0])'
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -r requirements.txt
	$(PY) -m pip install --quiet --no-deps -e .
	touch $@

# Lab settings: a double-click opens a chapter (.md) as a notebook (jupytext), no news pop-up.
$(LAB_SETTINGS)/overrides.json: scripts/jupyterlab_overrides.json $(STAMP)
	mkdir -p $(LAB_SETTINGS)
	cp $< $@

install: $(STAMP) $(LAB_SETTINGS)/overrides.json

book: install
	mkdir -p _build
	# Execute the chapters two at a time into the build's cache, then build (renders only).
	$(BOOK_ENV) timeout 2400 $(PY) scripts/prime_book_cache.py --jobs 2 \
	  || echo "cache priming stopped early; the build executes the chapters it left"
	$(BOOK_ENV) $(BIN)/jupyter-book build . -W -n --keep-going 2>&1 | tee _build/book.log
	$(PRINT_PDF)
	@echo "Website: $(CURDIR)/_build/html/index.html"

# The whole book on one HTML page (rendered from the execution cache, about 30 s), printed
# by headless Chromium (about 40 s). make_pdf.py skips, with a message, without Chromium.
define PRINT_PDF
$(BOOK_ENV) $(BIN)/jupyter-book build . --builder singlehtml -W -n --keep-going 2>&1 | tee _build/pdf.log
$(PY) scripts/make_pdf.py
endef

pdf: install
	mkdir -p _build
	$(PRINT_PDF)

lint: install
	$(BIN)/ruff check lecture_lib tests benchmarks scripts book/_ext
	$(BIN)/ruff format --check lecture_lib tests benchmarks scripts book/_ext
	$(PY) scripts/lint_notebooks.py

format: install
	$(BIN)/ruff check --fix lecture_lib tests benchmarks scripts book/_ext
	$(BIN)/ruff format lecture_lib tests benchmarks scripts book/_ext
	$(PY) scripts/lint_notebooks.py --fix

unit: install
	$(TEST_ENV) $(BIN)/pytest tests --ignore=tests/site -m "not student_copy" -n 2 -q

# Every chapter converted to .ipynb in $(1) and run as a test (fast mode) under the
# environment $(2).
define RUN_NBVAL
rm -rf $(1) && mkdir -p $(1)
$(PY) scripts/convert_notebooks.py $(1)
cd $(1) && $(2) $(CURDIR)/$(BIN)/pytest --nbval-lax --nbval-current-env \
  -p no:cacheprovider -n 2 --dist loadfile -q --rootdir=$(1) $(1)
endef

nbval: install
	$(call RUN_NBVAL,$(NB_TMP),$(TEST_ENV))
	# The student copies (make exercises): every check fails while its stub is untouched.
	$(TEST_ENV) $(BIN)/pytest tests/test_make_exercises.py -m student_copy -n 2 -q

# The unit tests and the chapters' checks once more under other floating-point kernels
# (scripts/float_kernels.py: NumPy's SIMD loops off, an older OpenBLAS kernel, numba for a
# generic CPU), so that no check is decided by the last bit of a float (CONTRIBUTING.md).
portable: install
	env $(FLOAT_ENV) $(PY) scripts/float_kernels.py --check
	env $(FLOAT_ENV) $(TEST_ENV) $(BIN)/pytest tests --ignore=tests/site -m "not student_copy" \
	  -n 2 -q -p no:cacheprovider
	$(call RUN_NBVAL,$(NB_TMP)-portable,env $(FLOAT_ENV) $(TEST_ENV))

site: install
	$(BIN)/pytest tests/site -q

test: lint unit nbval portable book site

lab: install
	$(BIN)/jupyter lab $(LAB_ROOT) notebooks/

bench: install
	$(PY) -m pip install --quiet -r requirements-bench.txt
	OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 MKL_NUM_THREADS=1 $(PY) benchmarks/run_all.py

exercises: install
	$(PY) scripts/make_exercises.py _build/exercises --ipynb

clean:
	rm -rf _build
