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
	$(PY) -m pytest -q -p no:cacheprovider

bench: $(STAMP)
	$(PY) cli.py bench

# Bounded fuzzing of the file readers (hypothesis); a crash it finds becomes a regression test.
fuzz: $(STAMP)
	$(PY) tests/fuzz_readers.py --seconds 60

clean:
	rm -rf $(VENV) demo-out .pytest_cache
