# calib: set-up, demo, tests and benchmarks. `make demo` and `make test` work on a fresh machine
# with Python 3.11 (they create .venv and install calib into it first).

PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
CALIB  := $(BIN)/calib
STAMP  := $(VENV)/.installed-stamp
DEMO   := runs/demo-ur10e

.PHONY: install demo test bench clean

install: $(STAMP)

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --disable-pip-version-check -e '.[test]'
	touch $(STAMP)

demo: $(STAMP)
	$(CALIB) model $(DEMO) --cell example_cell/ur10e/cell.yaml
	$(CALIB) measure $(DEMO) --driver sim --poses 90 --restart
	$(CALIB) measure $(DEMO) --driver sim --set verification --poses 30 --restart
	$(CALIB) identify $(DEMO)
	$(CALIB) verify $(DEMO)
	$(CALIB) export-urdf $(DEMO)

test: $(STAMP)
	$(BIN)/python -m pytest

bench: $(STAMP)
	$(BIN)/python bench/run_all.py

clean:
	rm -rf runs .pytest_cache
