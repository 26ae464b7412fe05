# ARA control stack: the developer entry points. Everything runs from the repo's own .venv.
#   make setup    Debian packages (as root), .venv from requirements.txt, ara_msgs, packages, firmware
#   make test     ruff + every package's tests + tests/ (runs setup first; idempotent)
#   make bench    every benchmark (<pkg>/bench/bench_*.py); `make bench PKG=ara_perception` for one
#   make colcon   builds the workspace with colcon into a temp dir, as on a ROS Jazzy robot
#   make demo     the mission in simulation (WORLD=two_slabs|step_down|ibeam or a world YAML path; OUT=demo_output)
SHELL := /bin/bash
VENV := .venv
PY := $(VENV)/bin/python
PKG ?=
WORLD ?= two_slabs
OUT ?= demo_output

.PHONY: setup test lint pytest bench colcon firmware clean demo

setup:
	@scripts/setup.sh

test: setup
	@scripts/test.sh

lint: setup
	@$(VENV)/bin/ruff check .
	@$(VENV)/bin/ruff format --check .

bench: setup
	@scripts/bench.sh $(PKG)

colcon: setup
	@scripts/colcon_check.sh

demo: setup
	@FASTRTPS_DEFAULT_PROFILES_FILE=$${FASTRTPS_DEFAULT_PROFILES_FILE:-$(CURDIR)/scripts/fastdds_profile.xml} \
	  $(VENV)/bin/ara-demo --world $(WORLD) --out $(OUT)

firmware:
	@$(MAKE) -s -C firmware all

clean:
	rm -rf build install log demo_output
