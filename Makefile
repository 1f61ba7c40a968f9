# Both targets create or update the project's virtual environment themselves.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.stamp-install

.PHONY: demo test bench fuzz venv clean

$(PY):
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip

# Re-install when pyproject.toml changes (editable install: code edits need no reinstall).
$(STAMP): pyproject.toml | $(PY)
	$(PY) -m pip install --quiet -e ".[test]"
	touch $(STAMP)

venv: $(STAMP)

demo: $(STAMP)
	$(PY) cli.py demo -o demo-out --force

test: $(STAMP)
	$(PY) -m ruff check .
	$(PY) -m ruff format --check .
	$(PY) -m pytest -q -n auto --dist loadfile -p no:cacheprovider

bench: $(STAMP)
	$(PY) cli.py bench

# A million fuzzed inputs over every reader and the command line, in-process (tests/fuzz_driver.py):
# seeded (FUZZ_SEED), resumable (interrupt it and run it again: it continues from fuzz-state.json),
# each input bounded in time and memory; findings go to fuzz-crashes/, exit 1 when there are any.
FUZZ_INPUTS ?= 1000000
FUZZ_SEED   ?= 0
fuzz: $(STAMP)
	nice $(PY) tests/fuzz_driver.py --inputs $(FUZZ_INPUTS) --seed $(FUZZ_SEED) --state fuzz-state.json

clean:
	rm -rf $(VENV) demo-out .pytest_cache fuzz-state.json fuzz-crashes
