# Two commands do all set-up on a fresh machine with Python 3.11 and make:
#   make reproduce   every experiment with its defaults -> out/ (figures, REPORT.md)
#   make test        the test suite
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
OUT    ?= out
export MUJOCO_GL ?= egl

.PHONY: test reproduce benchmark clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test,bench]'
	touch $@

test: $(STAMP)
	$(BIN)/python -m pytest -q

reproduce: $(STAMP)
	$(BIN)/python scripts/reproduce.py --out $(OUT)

benchmark: $(STAMP)
	$(BIN)/python scripts/benchmark.py --out $(OUT)

clean:
	rm -rf $(VENV) $(OUT)
