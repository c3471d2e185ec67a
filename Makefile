# Two commands on a fresh machine: `make demo` and `make test`.
# Both create the venv and build the workspace when needed (scripts/setup.sh).
SHELL := /bin/bash
TASK ?= jump
PYTEST_ARGS ?=

.PHONY: setup demo demo-mujoco lint test test-fast bench soak clean

setup:
	@bash scripts/setup.sh

# ROS 2: sim bridge + policy node + MCAP recorder as separate processes
demo: setup
	@. ./env.sh && install/efgcl_tools/lib/efgcl_tools/demo --task $(TASK)

# MuJoCo only: stand, a jump under the assist force alone, the trained teacher; saves a picture
demo-mujoco: setup
	@. ./env.sh && install/efgcl_train/lib/efgcl_train/mujoco_demo --task $(TASK)

# ruff (lint + format check), then every test: unit, multi-process ROS 2 (marker ros) and slow ones
test: setup lint
	@. ./env.sh && python -m pytest $(PYTEST_ARGS)

# the unit tier: no DDS processes, no slow training runs (under a minute)
test-fast: setup
	@. ./env.sh && python -m pytest -m "not ros and not slow and not cli" $(PYTEST_ARGS)

lint: setup
	@.venv/bin/ruff check . && .venv/bin/ruff format --check .

# every benchmark prints its figures and ends with RESULT name=value lines (one figure each)
bench: setup
	@. ./env.sh && python benchmarks/physics_rollout.py && python benchmarks/env_throughput.py \
		&& python benchmarks/policy_inference.py && python benchmarks/ros_latency.py \
		&& python benchmarks/recorder_ceiling.py && python benchmarks/lockstep_rate.py

# 10 minutes of bridge + policy (READY/RUNNING cycles) + recorder: losses, RSS growth, period p99
soak: setup
	@. ./env.sh && python benchmarks/soak.py --minutes 10

clean:
	rm -rf build install log env.sh
