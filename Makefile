# cascade_sim: `make demo` runs the main job on the built-in default model,
# `make test` runs the whole test suite. Both create .venv if it is missing.
PYTHON ?= python3.11
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
OUT    ?= out

.PHONY: demo test bench clean venv

venv: $(STAMP)

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $(STAMP)

demo: $(STAMP)
	MPLBACKEND=Agg $(BIN)/cascade-sim demo models/fan14.toml --out $(OUT) --scenarios scenarios/*.toml
	MPLBACKEND=Agg $(BIN)/python models/supersonic/seed_figures.py --out $(OUT)/seed_fan --quiet
	MPLBACKEND=Agg $(BIN)/cascade-sim campbell models/fan_blade_beam.toml --json $(OUT)/fan_blade_beam_campbell.json --plot $(OUT)

test: $(STAMP)
	MPLBACKEND=Agg $(BIN)/python -m pytest -q tests

bench: $(STAMP)
	for b in benchmarks/*.py; do MPLBACKEND=Agg $(BIN)/python $$b || exit 1; done

clean:
	rm -rf $(VENV) $(OUT) build src/*.egg-info
