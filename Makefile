# raymarch: `make demo` renders the default scene, `make test` runs the tests.
# Both set up what they need first: the Debian packages (installed when run as root or with
# password-less sudo, otherwise the exact apt-get command is printed) and a virtualenv in .venv.
# `make demo` installs only the runtime dependencies; `make test` adds the test environment.
# Every Python package either installs is pinned to one version by $(LOCK); `make lock`
# resolves the newest versions again and reruns the suite on them.

PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
LOCK := requirements/test.txt
DEMO_STAMP := $(VENV)/.demo-installed
TEST_STAMP := $(VENV)/.test-installed
PIP := $(BIN)/python -m pip install -q --constraint $(LOCK)

DEMO_PACKAGES := libegl1 libgl1
TEST_PACKAGES := $(DEMO_PACKAGES) libosmesa6 xvfb xauth glslang-tools parallel chromium admesh prusa-slicer

.PHONY: demo test lock docs-images system-demo system-test bench clean

demo: system-demo $(DEMO_STAMP)
	$(BIN)/raymarch render -o raymarch.png --size 1200x900

test: system-test $(TEST_STAMP)
	$(BIN)/ruff check raymarch tests
	$(BIN)/mypy
	$(BIN)/python -m pytest

bench: system-demo $(DEMO_STAMP)
	$(PIP) -e '.[bench]'
	$(BIN)/raymarch bench
	$(BIN)/raymarch animate --bench

docs-images: system-demo $(DEMO_STAMP)
	$(BIN)/python docs/make_images.py

system-demo:
	@$(MAKE) --no-print-directory _system PACKAGES="$(DEMO_PACKAGES)"

system-test:
	@$(MAKE) --no-print-directory _system PACKAGES="$(TEST_PACKAGES)"

# Find which of $(PACKAGES) are missing (plus python3-venv if venv cannot bootstrap pip).
_system:
	@missing=""; \
	for p in $(PACKAGES); do \
	  dpkg-query -W -f='$${Status}' $$p 2>/dev/null | grep -q "install ok installed" || missing="$$missing $$p"; \
	done; \
	$(PYTHON) -c "import ensurepip, venv" 2>/dev/null || missing="$$missing python3-venv"; \
	if [ -n "$$missing" ]; then \
	  echo "raymarch needs the Debian package(s):$$missing"; \
	  if [ "$$(id -u)" = 0 ]; then \
	    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends $$missing; \
	  elif command -v sudo >/dev/null 2>&1 && sudo -n true 2>/dev/null; then \
	    sudo apt-get update -qq && sudo DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends $$missing; \
	  else \
	    echo "install them with: sudo apt-get install$$missing"; exit 1; \
	  fi; \
	fi

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)

# The project is built without isolation from the locked hatchling, so that nothing unpinned is
# fetched; hatchling stays out of .venv for the demo.
$(DEMO_STAMP): pyproject.toml $(LOCK) | $(BIN)/python
	$(PIP) pip
	$(BIN)/python -m pip install -q --constraint $(LOCK) --build-constraint $(LOCK) -e .
	@touch $@

$(TEST_STAMP): $(DEMO_STAMP)
	$(PIP) -e '.[test]'
	@touch $@

# Resolve the newest versions the ranges in pyproject.toml allow (for Python 3.11 and newer, on
# every platform), rebuild .venv from them and run the suite. Commit requirements/test.txt if it passes.
LOCK_TOOL := $(VENV)-lock
lock:
	rm -rf $(LOCK_TOOL) && $(PYTHON) -m venv $(LOCK_TOOL) && $(LOCK_TOOL)/bin/python -m pip install -q uv
	$(LOCK_TOOL)/bin/uv pip compile pyproject.toml requirements/tools.in --extra test --upgrade \
	  --universal --python-version 3.11 --annotation-style line --custom-compile-command 'make lock' -o $(LOCK)
	rm -rf $(LOCK_TOOL) $(VENV)
	$(MAKE) --no-print-directory test

clean:
	rm -rf $(VENV) $(VENV)-lock build dist *.egg-info .pytest_cache raymarch.png
