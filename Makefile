# Two commands on a fresh machine: `make run` and `make test`. Everything else builds on them.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed-stamp

.PHONY: run test lint bench evaluate browser clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[test]'
	touch $(STAMP)

# Debian's chromium + chromium-driver serve the browser tests (a test tool's own browser download
# cannot work offline). Installed only when missing; needs root or sudo.
browser:
	@if command -v chromium >/dev/null 2>&1 && command -v chromedriver >/dev/null 2>&1; then :; else \
	  SUDO=$$( [ "$$(id -u)" = 0 ] || echo sudo ); \
	  $$SUDO apt-get update -qq && $$SUDO apt-get install -y -qq chromium chromium-driver; fi

run: $(STAMP)
	$(BIN)/drilldiag app --host 127.0.0.1 --port 8050

test: $(STAMP) browser
	$(BIN)/ruff check drilldiag app tests benchmarks
	$(BIN)/python -m pytest -n 2 -q

lint: $(STAMP)
	$(BIN)/ruff check drilldiag app tests benchmarks
	$(BIN)/ruff format --check drilldiag app tests benchmarks

bench: $(STAMP) browser
	$(BIN)/python -m benchmarks

evaluate: $(STAMP)
	$(BIN)/drilldiag evaluate

clean:
	rm -rf $(VENV) .pytest_cache .ruff_cache
