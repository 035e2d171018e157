# rhycap_live: `make demo` runs the main job on bundled data, `make test` runs every test.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: demo demo-system test system apt lint typecheck unit integration bench clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(STAMP): pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e '.[dev]'
	touch $(STAMP)

demo: demo-system $(STAMP)
	$(BIN)/rhycap-live demo

# System parts (tools/system-parts.sh says what each is, per Debian package): each is installed
# only where its command or library is missing, and one that cannot be installed never stops the
# run (the tests that need it skip and say why). The demo needs headless OpenGL and the HUD's font
# only; the tests also need a JACK server, Node.js with npm, the X11/GL libraries bpy loads and
# Xvfb (the real window on an X server).
DEMO_PARTS := gl fonts
TEST_PARTS := jack gl fonts node osc blender xvfb
# The glTF validator (npm), installed into the checkout.
VALIDATOR := .cache/node/node_modules/gltf-validator
# Blender as a Python module (bpy, for the Blender import test) in its own virtual
# environment: bpy 4.5 runs on CPython 3.11 only and pins numpy < 2, which .venv's is not.
BPY_VERSION := 4.5.17
BPY         := bpy==$(BPY_VERSION)
BPY_PYTHON  ?= python3.11
BLENDER     := .cache/blender/.bpy-$(BPY_VERSION)

demo-system:
	@sh tools/system-parts.sh $(DEMO_PARTS)

system: apt $(VALIDATOR) $(BLENDER)

apt:
	@sh tools/system-parts.sh $(TEST_PARTS)

$(VALIDATOR): | apt
	@if command -v npm >/dev/null 2>&1; then \
	  npm install --silent --no-audit --no-fund --prefix .cache/node gltf-validator@2.0.0-dev.3.10 >/dev/null || \
	  echo "note: npm could not install gltf-validator: the glTF validation test will skip"; \
	else echo "note: no npm: the glTF validation test will skip"; fi

$(BLENDER): | apt
	@if command -v $(BPY_PYTHON) >/dev/null 2>&1; then \
	  { $(BPY_PYTHON) -m venv .cache/blender && \
	    .cache/blender/bin/python -m pip install -qqq --disable-pip-version-check $(BPY) && \
	    touch $@; } || \
	  echo "note: pip could not install $(BPY) into .cache/blender: the Blender import test will skip"; \
	else echo "note: no $(BPY_PYTHON) for $(BPY): the Blender import test will skip"; fi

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
