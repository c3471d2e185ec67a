# Two commands on a fresh machine: `make demo` and `make test`.
# Both create the venv and build the workspace when needed (scripts/setup.sh).
SHELL := /bin/bash
TASK ?= jump
PYTEST_ARGS ?=

.PHONY: setup demo test bench clean

setup:
	@bash scripts/setup.sh

demo: setup
	@. ./env.sh && python -m efgcl_train.demo --task $(TASK)

test: setup
	@. ./env.sh && python -m pytest $(PYTEST_ARGS)

bench: setup
	@. ./env.sh && python benchmarks/physics_rollout.py && python benchmarks/env_throughput.py

clean:
	rm -rf build install log env.sh
