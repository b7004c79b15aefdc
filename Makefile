# Two commands do all the set-up: `make serve` (runtime only) and `make test` (adds the test extra).
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
# The install is redone when pyproject.toml or setup.py change, or a module is added, moved or
# removed: the editable install is strict (a tree of links under build/, one per file, that
# pyright and editors read as the package letitroll), and a new file needs a new link.
HASH := $(shell { cat pyproject.toml setup.py; find . -name '*.py' -not -path './.venv/*' \
	-not -path './build/*' -not -path './tests/*' -not -name _loop_ffi.py | LC_ALL=C sort; } \
	| cksum | cut -d' ' -f1)
EDITABLE := --config-settings editable_mode=strict
RUNTIME_STAMP := $(VENV)/.runtime-$(HASH)
TEST_STAMP := $(VENV)/.test-$(HASH)
# Type stubs of the installed mujoco for pyright (its wheel has compiled modules, no .pyi).
MUJOCO_STUBS := build/typings/mujoco/__init__.pyi
# The closed loop in C: an editable install builds it in place; rebuilt when a source changes.
LOOP_SOURCES := $(wildcard core/loop/*.c core/loop/*.h core/controllers/*.c core/controllers/*.h) \
	core/loop/ffi_builder.py
LOOP_STAMP := $(VENV)/.loop-built

.PHONY: serve run test test-fast lint typecheck format bench screenshot clean

# A C compiler for the closed loop: installed from Debian when missing and we may (root).
COMPILER := $(VENV)/.compiler
$(COMPILER):
	@command -v cc >/dev/null 2>&1 || { \
	  if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then \
	    DEBIAN_FRONTEND=noninteractive apt-get update -qq && \
	    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq build-essential python3-dev >/dev/null; \
	  else echo "letitroll compiles its closed loop in C: install a C compiler (Debian: \
	sudo apt-get install build-essential python3-dev)" >&2; exit 1; fi; }
	@mkdir -p $(VENV) && touch $@

$(BIN)/python: | $(COMPILER)
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip "setuptools>=77"

$(RUNTIME_STAMP): $(BIN)/python pyproject.toml setup.py
	$(BIN)/python -m pip install --quiet $(EDITABLE) -e .
	rm -f $(VENV)/.runtime-*
	touch $@ $(LOOP_STAMP)

$(TEST_STAMP): $(BIN)/python pyproject.toml setup.py
	$(BIN)/python -m pip install --quiet $(EDITABLE) -e '.[test]'
	rm -f $(VENV)/.test-* $(VENV)/.runtime-*
	touch $@ $(RUNTIME_STAMP) $(LOOP_STAMP)

# After an edit of the C loop: compile it again in place (what the editable install did).
$(LOOP_STAMP): $(LOOP_SOURCES) | $(RUNTIME_STAMP)
	$(BIN)/python setup.py --quiet build_ext --inplace
	touch $@

$(MUJOCO_STUBS): $(TEST_STAMP)
	rm -rf build/typings.new
	$(BIN)/pybind11-stubgen --ignore-all-errors -o build/typings.new mujoco
	rm -rf build/typings
	mv build/typings.new build/typings

# `make serve PORT=8123 SCENE=basin ...`: each variable given on make's command line (not one
# from the environment, where PORT or HOST may mean something else) becomes the serve option of
# that name (MAX_SNAPSHOT_MB is --max-snapshot-mb); ARGS='...' passes anything else as it is.
SERVE_OPTIONS := PORT HOST SCENE SENSORS CONTROLLER PRESET SEED ROBOTS SNAPSHOT SNAPSHOTS \
	MAX_SNAPSHOT_MB
serve_flag = --$(subst _,-,$(shell echo $(1) | tr A-Z a-z))
SERVE_ARGS := $(foreach name,$(SERVE_OPTIONS),$(if $(filter command line,$(origin $(name))),$(call serve_flag,$(name)) '$($(name))'))

serve: $(RUNTIME_STAMP) $(LOOP_STAMP)
	$(BIN)/letitroll serve $(SERVE_ARGS) $(ARGS)

# `make run ARGS='--scene basin --seconds 60'`: `letitroll run` from the venv with ARGS (the
# command itself is $(BIN)/letitroll, on PATH after `. .venv/bin/activate`).
run: $(RUNTIME_STAMP) $(LOOP_STAMP)
	$(BIN)/letitroll run $(ARGS)

test: $(TEST_STAMP) $(MUJOCO_STUBS) $(LOOP_STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/pyright
	$(BIN)/python -m pytest -q

# The core's tests while working: no browser, no whole processes or wheel (about a minute).
test-fast: $(TEST_STAMP) $(LOOP_STAMP)
	$(BIN)/python -m pytest -q -m "not slow" --ignore-glob='tests/test_lab_*'

lint: $(TEST_STAMP)
	$(BIN)/ruff check .

typecheck: $(TEST_STAMP) $(MUJOCO_STUBS)
	$(BIN)/pyright

format: $(TEST_STAMP)
	$(BIN)/ruff format .
	$(BIN)/ruff check --fix .

bench: $(RUNTIME_STAMP) $(LOOP_STAMP)
	$(BIN)/letitroll bench

# static/lab.png for the README: the running lab photographed in headless chromium.
screenshot: $(TEST_STAMP)
	$(BIN)/python -m letitroll.lab_tools.screenshot static/lab.png

clean:
	rm -rf $(VENV) build *.egg-info core/loop/_closed_loop*.so core/loop/_loop_ffi.py
