# rhycap_live: `make demo` runs the main job on bundled data, `make test` runs every test.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: demo test system apt lint typecheck unit integration bench clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(STAMP): pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e '.[dev]'
	touch $(STAMP)

demo: apt $(STAMP)
	$(BIN)/rhycap-live demo

# Debian packages the tests need, where root: a JACK server (real virtual MIDI ports), Mesa's
# EGL and llvmpipe (headless OpenGL) and Node.js (Khronos's glTF validator).
APT_PACKAGES := jackd2 libegl1 libgl1 libgl1-mesa-dri fontconfig libfreetype6 fonts-dejavu-core nodejs npm
# The glTF validator (npm), installed into the checkout.
VALIDATOR := .cache/node/node_modules/gltf-validator

system: apt $(VALIDATOR)

$(VALIDATOR): | apt
	@if command -v npm >/dev/null 2>&1; then \
	  npm install --silent --no-audit --no-fund --prefix .cache/node gltf-validator@2.0.0-dev.3.10 >/dev/null || \
	  echo "note: npm could not install gltf-validator: the glTF validation test will skip"; \
	else echo "note: no npm: the glTF validation test will skip"; fi

apt:
	@if command -v jackd >/dev/null 2>&1 && command -v npm >/dev/null 2>&1 && \
	  ldconfig -p | grep -q libEGL.so.1 && ls /usr/lib/*/dri/swrast_dri.so >/dev/null 2>&1 && \
	  fc-list 2>/dev/null | grep -q DejaVuSans; then :; \
	elif [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then \
	  export DEBIAN_FRONTEND=noninteractive; \
	  apt-get install -y -q --no-install-recommends $(APT_PACKAGES) >/dev/null 2>&1 || \
	  { apt-get update -q >/dev/null && apt-get install -y -q --no-install-recommends $(APT_PACKAGES); }; \
	else echo "note: no root to install system parts (apt-get install $(APT_PACKAGES)):" \
	  "the tests that need a missing one will skip"; fi

lint: $(STAMP)
	$(BIN)/ruff check rhycap_live tests
	$(BIN)/ruff format --check rhycap_live tests

typecheck: $(STAMP)
	$(BIN)/mypy

unit: $(STAMP)
	$(BIN)/pytest tests/unit -q

integration: system $(STAMP)
	$(BIN)/pytest tests/integration -q

test: system lint typecheck $(STAMP)
	$(BIN)/pytest tests -q

bench: $(STAMP)
	$(BIN)/rhycap-live bench

clean:
	rm -rf $(VENV) out .cache .pytest_cache .mypy_cache .ruff_cache .hypothesis
