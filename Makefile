# raymarch: `make demo` renders the default scene, `make test` runs the tests.
# Both set up what they need first: the Debian packages (installed when run as root or with
# password-less sudo, otherwise the exact apt-get command is printed) and a virtualenv in .venv.

PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

DEMO_PACKAGES := libegl1 libgl1
TEST_PACKAGES := $(DEMO_PACKAGES) libosmesa6 xvfb xauth glslang-tools parallel chromium

.PHONY: demo test docs-images system-demo system-test bench clean

demo: system-demo $(STAMP)
	$(BIN)/raymarch render -o raymarch.png --size 1200x900

test: system-test $(STAMP)
	$(BIN)/ruff check raymarch tests
	$(BIN)/mypy
	$(BIN)/python -m pytest

bench: system-demo $(STAMP)
	$(BIN)/python -m pip install -q -e '.[bench]'
	$(BIN)/raymarch bench
	$(BIN)/raymarch animate --bench

docs-images: system-demo $(STAMP)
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

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q -e '.[test]'
	@touch $@

clean:
	rm -rf $(VENV) build dist *.egg-info .pytest_cache raymarch.png
