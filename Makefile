# dsgen: the two commands of the README.
#   make demo   set up (system packages, .venv, dsgen) and run the main job on the embedded default
#   make test   set up, then run the whole test suite
# Run as root on Debian; system packages are installed with apt-get only when missing.

SHELL        := /bin/bash
PYTHON       ?= python3
VENV         := .venv
BIN          := $(VENV)/bin
DSGEN        := $(BIN)/dsgen
DEMO_DIR     ?= build/demo
# Debian packages the tool chain needs: GHDL (VHDL simulation), gcc (host C), the ARM cross
# compiler (bare-metal build), Yosys (resource estimates).
APT_PACKAGES := ghdl ghdl-llvm gcc make yosys gcc-arm-none-eabi libnewlib-arm-none-eabi octave octave-fuzzy-logic-toolkit tcl iverilog verilator

.PHONY: demo test lint setup system-packages clean

setup: system-packages $(VENV)/.installed

system-packages:
	@missing=""; for p in $(APT_PACKAGES); do \
	  dpkg-query -W -f='$${Status}' $$p 2>/dev/null | grep -q "install ok installed" || missing="$$missing $$p"; \
	done; \
	if [ -n "$$missing" ]; then \
	  echo "installing system packages:$$missing"; \
	  if [ "$$(id -u)" != 0 ]; then echo "error: need root to apt-get install$$missing" >&2; exit 1; fi; \
	  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $$missing >/dev/null; \
	fi

$(VENV)/.installed: pyproject.toml
	@test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q -e '.[test]'
	@touch $@

demo: setup
	@bash examples/paper_pipeline.sh $(DSGEN) $(DEMO_DIR)

# The suite runs on every core (pytest-xdist); a test file stays on one worker, so its
# module fixtures (GHDL builds, syntheses) are built once.
test: setup lint
	$(BIN)/python -m pytest -q -n auto --dist loadfile

# style and types, enforced in CI as part of make test (configured in pyproject.toml)
lint: setup
	$(BIN)/ruff check dsgen tests benchmarks examples
	$(BIN)/ruff format --check dsgen tests benchmarks examples
	$(BIN)/mypy

clean:
	rm -rf build .pytest_cache
