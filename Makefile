# Two commands do all the set-up: `make serve` (runtime only) and `make test` (adds the test extra).
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
HASH := $(shell cksum < pyproject.toml | cut -d' ' -f1)
RUNTIME_STAMP := $(VENV)/.runtime-$(HASH)
TEST_STAMP := $(VENV)/.test-$(HASH)
# Type stubs of the installed mujoco for pyright (its wheel has compiled modules, no .pyi).
MUJOCO_STUBS := build/typings/mujoco/__init__.pyi

.PHONY: serve test lint typecheck format bench screenshot clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(RUNTIME_STAMP): $(BIN)/python pyproject.toml
	$(BIN)/python -m pip install --quiet -e .
	rm -f $(VENV)/.runtime-*
	touch $@

$(TEST_STAMP): $(BIN)/python pyproject.toml
	$(BIN)/python -m pip install --quiet -e '.[test]'
	rm -f $(VENV)/.test-* $(VENV)/.runtime-*
	touch $@ $(RUNTIME_STAMP)

$(MUJOCO_STUBS): $(TEST_STAMP)
	rm -rf build/typings.new
	$(BIN)/pybind11-stubgen --ignore-all-errors -o build/typings.new mujoco
	rm -rf build/typings
	mv build/typings.new build/typings

serve: $(RUNTIME_STAMP)
	$(BIN)/letitroll serve

test: $(TEST_STAMP) $(MUJOCO_STUBS)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/pyright
	$(BIN)/python -m pytest -q

lint: $(TEST_STAMP)
	$(BIN)/ruff check .

typecheck: $(TEST_STAMP) $(MUJOCO_STUBS)
	$(BIN)/pyright

format: $(TEST_STAMP)
	$(BIN)/ruff format .
	$(BIN)/ruff check --fix .

bench: $(RUNTIME_STAMP)
	$(BIN)/letitroll bench

# static/lab.png for the README: the running lab photographed in headless chromium.
screenshot: $(TEST_STAMP)
	$(BIN)/python -m app.screenshot static/lab.png

clean:
	rm -rf $(VENV) build *.egg-info
