# TAL: `make run` sets up and runs the demo in the simulator; `make test` sets up and runs the tests.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

.PHONY: run test test-all setup system-deps clean typecheck pictures

$(PY):
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip

$(STAMP): $(PY) pyproject.toml
	$(PY) -m pip install --quiet -e '.[test]'
	# Storm (GPL-3) only cross-checks tal gspn's solver in a test: optional, and its absence is said
	$(PY) -m pip install --quiet 'stormpy>=2.0' || echo "note: stormpy not installed; the Storm cross-check of tal gspn is skipped"
	# Ray (tal bench --engine ray, ~30 s and 250 MB to install) and Optuna (tal tune): optional extras
	$(PY) -m pip install --quiet -e '.[ray,tune]' || echo "note: ray/optuna not installed; tal bench --engine ray and tal tune say so, their tests skip"
	touch $(STAMP)

# Offscreen rendering (tal run --render) needs Debian's OSMesa; everything else runs without it,
# so a machine where it cannot be installed still runs and tests (rendering then says so and is skipped).
system-deps:
	@if ! ldconfig -p 2>/dev/null | grep -q libOSMesa; then \
	  if command -v apt-get >/dev/null 2>&1 && [ "$$(id -u)" = 0 ]; then \
	    (apt-get update -qq && apt-get install -y -qq libosmesa6 >/dev/null) || echo "note: libosmesa6 not installed; offscreen rendering is off"; \
	  else echo "note: libosmesa6 missing and cannot be installed here; offscreen rendering is off"; fi; \
	fi
	@# headless Chromium (the report's browser tests) and Xvfb (the viewer's): their tests skip without them
	@if ! command -v chromium >/dev/null 2>&1 || ! command -v chromedriver >/dev/null 2>&1 || ! command -v Xvfb >/dev/null 2>&1; then \
	  if command -v apt-get >/dev/null 2>&1 && [ "$$(id -u)" = 0 ]; then \
	    (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium chromium-driver xvfb >/dev/null) \
	      || echo "note: chromium/xvfb not installed; the browser and viewer tests will skip"; \
	  else echo "note: chromium, chromium-driver or xvfb missing and cannot be installed here; their tests will skip"; fi; \
	fi

setup: $(STAMP) system-deps

run: $(STAMP) system-deps
	$(VENV)/bin/tal run programs/demo.tal --trace demo.trace.jsonl

# the default selection on every core (pytest-xdist; worksteal evens out the long tests); `pytest FILE`
# alone still runs in one process
test: $(STAMP) system-deps
	$(PY) -m pytest -m "not slow" -n auto --dist worksteal --durations=15

test-all: $(STAMP) system-deps
	$(PY) -m pytest

# The README's pictures, drawn by today's code (BENCH_TRIALS=50 for a quick bench picture).
pictures: $(STAMP) system-deps
	$(PY) tools/make_pictures.py --bench-trials $(or $(BENCH_TRIALS),500)

clean:
	rm -rf $(VENV) build dist *.egg-info .pytest_cache

# mypy on runtime/ and tal/ ([tool.mypy] in pyproject.toml); `make test` runs it too (tests/test_typecheck.py)
typecheck: $(STAMP)
	$(PY) -m mypy
