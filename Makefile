# Two commands on a fresh machine: `make run` and `make test`. Everything else builds on them.
# A fresh Debian machine needs only make: python3 (>= 3.11) with venv, and chromium for the browser
# tests, come from apt when missing (as root, or through sudo).
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed-stamp
SUDO := $(shell [ "$$(id -u)" = 0 ] || echo sudo)
APT := $(SUDO) env DEBIAN_FRONTEND=noninteractive apt-get
HOST ?= 127.0.0.1
PORT ?= 8050
AUTH_FILE ?=

.PHONY: run test lint format bench evaluate browser python clean

# python3 >= 3.11 from Debian when missing (python3-venv too: Debian's python3 lacks ensurepip without it).
python:
	@$(PYTHON) -c 'import sys; sys.exit(sys.version_info < (3, 11))' 2>/dev/null || { \
	  echo "make: installing python3 and python3-venv from Debian"; \
	  $(APT) update -qq && $(APT) install -y -qq python3 python3-venv; }
	@$(PYTHON) -c 'import sys; sys.exit(sys.version_info < (3, 11))' || \
	  { echo "make: drilldiag needs Python >= 3.11; set PYTHON=python3.11 (or newer)"; exit 1; }

$(STAMP): pyproject.toml
	$(MAKE) --no-print-directory python
	[ -x $(BIN)/python ] || $(PYTHON) -m venv $(VENV) || { rm -rf $(VENV); $(APT) update -qq && \
	  $(APT) install -y -qq python3-venv && $(PYTHON) -m venv $(VENV); }
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[app,evaluate,test]'
	touch $(STAMP)

# Debian's chromium + chromium-driver serve the browser tests (a test tool's own browser download
# cannot work offline). Installed only when missing.
browser:
	@if command -v chromium >/dev/null 2>&1 && command -v chromedriver >/dev/null 2>&1; then :; else \
	  echo "make: installing chromium and chromium-driver from Debian"; \
	  $(APT) update -qq && $(APT) install -y -qq chromium chromium-driver; fi

run: $(STAMP)
	$(BIN)/drilldiag app --host $(HOST) --port $(PORT) $(if $(AUTH_FILE),--auth-file $(AUTH_FILE))

# --durations=80 prints the lines tests/durations.txt holds (the slowest first: tests/conftest.py).
test: $(STAMP) browser
	$(BIN)/ruff check .
	$(BIN)/lint-imports
	$(BIN)/python -m pytest -n 2 --dist loadgroup -q --durations=80

lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/lint-imports

bench: $(STAMP) browser
	$(BIN)/python -m benchmarks

evaluate: $(STAMP)
	$(BIN)/drilldiag evaluate

clean:
	rm -rf $(VENV) .pytest_cache .ruff_cache
