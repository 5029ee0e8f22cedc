# Two commands do all set-up on a fresh machine with CPython 3.11 and make:
#   make reproduce   every experiment at its claims' sizes where they fit (REPORT.md's header
#                    names each size beside its default) -> out/ (figures, REPORT.md)
#   make test        the test suite
# Both install exactly requirements.lock (hash-checked) into .venv, then the project, editable,
# with uv (itself pinned with hashes in requirements-uv.lock, in .venv-uv): a fifth of pip's
# CPU time, as it installs in parallel and compiles no bytecode ahead of the first import.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
LOCK   := requirements.lock
OUT    ?= out
UV_LOCK := requirements-uv.lock
BASELINES_LOCK := requirements-baselines.lock
BASELINES := $(VENV)/.baselines
# PyTorch, installed per platform as its documentation says; on the lab's machines this
# version is the CPU build (a newer one, or none pinned, may fetch a CUDA build of GBs).
TORCH ?= torch==2.13.0
UV_VENV := .venv-uv
UV      := $(UV_VENV)/bin/uv

# The one Python the lock is resolved for and the suite runs on (pyproject's requires-python).
CHECK_PYTHON = $(1) -c 'import sys; v = sys.version_info; sys.exit(0 if v[:2] == (3, 11) else f"rl-control-lab needs Python 3.11; $(1) is {v[0]}.{v[1]}.{v[2]} (make PYTHON=python3.11 ...)")'

.PHONY: test reproduce benchmark docs baselines lock test-latest clean

$(UV): $(UV_LOCK)
	@$(call CHECK_PYTHON,$(PYTHON))
	rm -rf $(UV_VENV)
	$(PYTHON) -m venv $(UV_VENV)
	$(UV_VENV)/bin/python -m pip install --quiet --no-deps --require-hashes -r $(UV_LOCK)
	touch $@

$(STAMP): pyproject.toml $(LOCK) $(UV)
	@$(call CHECK_PYTHON,$(PYTHON))
	rm -rf $(VENV)
	$(PYTHON) -m venv $(VENV)
	$(UV) pip install --quiet --python $(BIN)/python --no-deps --require-hashes -r $(LOCK)
	$(UV) pip install --quiet --python $(BIN)/python --no-deps --no-build-isolation --no-index -e .
	touch $@

test: $(STAMP)
	$(BIN)/python -m pytest -q -n 2

reproduce: $(STAMP)
	$(BIN)/python scripts/reproduce.py --out $(OUT)

benchmark: $(STAMP)
	$(BIN)/python scripts/benchmark.py --out $(OUT)

# The baselines extra (Stable-Baselines3, locked apart with hashes) and PyTorch into .venv;
# `make test` then runs the tests of rl.baselines too (without it, they skip).
$(BASELINES): $(STAMP) $(BASELINES_LOCK)
	$(BIN)/python -m pip install --quiet --disable-pip-version-check --no-warn-conflicts '$(TORCH)'
	$(UV) pip install --quiet --python $(BIN)/python --no-deps --require-hashes -r $(BASELINES_LOCK)
	touch $@

baselines: $(BASELINES)

# The documentation site (mkdocs.yml) into site/, strict: a broken link, a missing page or an
# unresolved API reference fails. Open site/index.html from disk; `$(BIN)/mkdocs serve` for a
# live preview.
docs: $(STAMP)
	NO_MKDOCS_2_WARNING=1 $(BIN)/mkdocs build --strict --site-dir site

# Resolves the locks from pyproject.toml (dependencies, every extra, the build system; the
# baselines extra in a lock of its own), keeping
# the current lock's pins (scripts/lock.py --upgrade takes the newest releases the index serves);
# run `make test reproduce` on it before committing it.
lock: $(UV)
	$(UV_VENV)/bin/python scripts/lock.py --uv $(UV) --out $(LOCK)

# The suite on the newest releases pyproject.toml allows, in a separate environment, so that an
# upstream break shows as a failing command rather than a broken fresh clone. Needs the index.
test-latest:
	@$(call CHECK_PYTHON,$(PYTHON))
	rm -rf .venv-latest
	$(PYTHON) -m venv .venv-latest
	.venv-latest/bin/python -m pip install --quiet --upgrade pip
	.venv-latest/bin/python -m pip install --quiet --upgrade -e '.[test,bench,docs]'
	.venv-latest/bin/python -m pip freeze --exclude-editable
	RL_LAB_LATEST=1 .venv-latest/bin/python -m pytest -q -n 2

clean:
	rm -rf $(VENV) $(UV_VENV) .venv-latest $(OUT) site
