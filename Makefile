# Set-up and everyday commands. Everything installs into ./.venv on first use.
#   make dashboard   start the dashboard on http://localhost:5006/main (this machine only)
#   make classroom   serve it to a class on the local network; prints the URL to open
#   make test        run the whole test suite (core + real-browser tests)
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: dashboard classroom test test-core test-browser figures screenshots bench clean-cache browser

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --upgrade pip
	$(BIN)/python -m pip install -e '.[test]'
	touch $(STAMP)

browser: $(STAMP)
	PYTHON=$(BIN)/python sh tools/install-browser.sh

dashboard: $(STAMP)   # this machine's hosts only, sessions bound to their browser, no cookies/headers in tokens
	$(BIN)/panel serve app/main.py --warm --port $${PORT:-5006} --address $${ADDRESS:-localhost} --allow-websocket-origin=$${ORIGIN:-localhost:$${PORT:-5006}} --auth-module app/guard.py --include-headers=':=' --include-cookies=':='

classroom: $(STAMP)   # every interface, signed session ids, no cookies/headers in tokens (app/serve.py)
	$(BIN)/python -m app.serve --port $${PORT:-5006}

test: $(STAMP) browser
	$(BIN)/python -m pytest

test-core: $(STAMP)
	$(BIN)/python -m pytest -m "not browser and not server"

test-browser: $(STAMP) browser
	$(BIN)/python -m pytest -m "browser or server"

figures: $(STAMP)
	$(BIN)/python -m ftc_core.figures

screenshots: $(STAMP) browser   # the browser tests, writing their screenshots into assets/
	FTC_SCREENSHOTS=assets $(BIN)/python -m pytest -m browser

bench: $(STAMP) browser
	$(BIN)/python bench/bench_simulate.py
	$(BIN)/python bench/bench_regions.py
	$(BIN)/python bench/bench_dashboard.py
	$(BIN)/python bench/bench_classroom.py
	$(BIN)/python bench/bench_campaign.py
	$(BIN)/python bench/bench_estimators.py

clean-cache:   # numba's on-disk cache does not notice edits in other modules
	find ftc_core -name '*.nbi' -delete -o -name '*.nbc' -delete
