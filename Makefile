# Set-up and everyday commands. Everything installs into ./.venv on first use.
#   make dashboard   start the dashboard on http://localhost:5006/main (this machine only); the first time
#                    about 8 minutes on 2 cores (the install, then numba compiling), later seconds
#   make classroom   serve it to a class on the local network; prints the URL to open
#                    (PROCS=N: N processes behind HAProxy, for N cores, one lecture in Redis, each restarted when it
#                    exits; POOL=K pages built ahead each at least, default 30 in all, more after a larger class
#                    came, within POOL_MB=MB in all, default a quarter of the memory available)
#                    and the lecturer's link; LESSON=FILE: a lesson to lead (lessons/lecturers-guide.toml)
#   make test        run the whole test suite (core, slow, real-browser and server tests, then the stock-mode
#                    subset, make test-stock): what CI runs;
#                    about 25 minutes on 2 cores; installs HAProxy, Redis and Chromium with apt-get (as root) if
#                    missing, and axe-core with npm
#   make test-core   the quick headless tests (no browser, no server, nothing marked slow): about a minute and
#                    a half on two free cores (94 s measured), several minutes on a busy machine (6 min at load 13)
#   make test-slow   the slow headless tests (docs build, notebooks, wheel build, campaigns in processes)
#   make test-browser the real-browser and server tests
#   make test-stock  the browser tests marked stock, the page in stock mode (FTC_STOCK=1: no performance patch,
#                    no pool; docs/design.md): the first step of a Panel or Bokeh upgrade; make test runs it too
#   make docs        build the docs site into site/ (MkDocs, every warning an error)
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
PROCS  ?= 1
POOL   ?=
LESSON ?=

.PHONY: dashboard classroom proxy broker docs test test-core test-slow test-browser test-stock figures screenshots bench clean-cache browser axe

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --upgrade pip
	$(BIN)/python -m pip install -e '.[test]'
	touch $(STAMP)

browser: $(STAMP)
	@echo "make: a Chromium for the browser tests (Debian's or Playwright's; else apt-get install chromium, as root)"
	PYTHON=$(BIN)/python sh tools/install-browser.sh

axe:   # axe-core 4.x from the npm registry, for the accessibility tests
	sh tools/install-axe.sh

dashboard: $(STAMP)   # this machine's hosts only, sessions bound to their browser, no cookies/headers in tokens
	$(BIN)/ftc-dashboard --port $${PORT:-5006} --address $${ADDRESS:-localhost} --allow-websocket-origin=$${ORIGIN:-localhost:$${PORT:-5006}}

proxy:
	@echo "make: HAProxy for the classroom tests and PROCS > 1 (apt-get install haproxy, as root, if missing)"
	sh tools/install-proxy.sh

broker:
	sh tools/install-redis.sh

classroom: $(STAMP) $(if $(filter-out 1,$(PROCS)),proxy broker)   # every interface, signed session ids, no cookies/headers in tokens (ftc-classroom: app/serve.py)
	$(BIN)/ftc-classroom --port $${PORT:-5006} --procs $(PROCS) $(if $(POOL),--pool $(POOL)) $(if $(POOL_MB),--pool-memory $(POOL_MB)) $(if $(LESSON),--lesson $(LESSON))

docs: $(STAMP)
	$(BIN)/mkdocs build --strict

test: $(STAMP) browser axe proxy broker
	$(BIN)/python -m pytest
	$(BIN)/python -m pytest --stock      # the tests marked stock again, the page in stock mode (FTC_STOCK=1)

test-core: $(STAMP) broker
	$(BIN)/python -m pytest -m "not browser and not server and not slow"

test-slow: $(STAMP)
	$(BIN)/python -m pytest -m "slow and not browser and not server"

test-browser: $(STAMP) browser axe proxy broker
	$(BIN)/python -m pytest -m "browser or server"

test-stock: $(STAMP) browser axe proxy broker
	$(BIN)/python -m pytest --stock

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
	$(BIN)/python bench/bench_lecture.py

clean-cache:   # numba's on-disk cache does not notice edits in other modules
	find ftc_core -name '*.nbi' -delete -o -name '*.nbc' -delete
