# The two commands of the README: `make demo` and `make test`. Each sets up what it needs.
SHELL := /bin/bash
.DEFAULT_GOAL := help
ENV := source scripts/env.sh &&

.PHONY: help setup demo test lint bench clean

help:
	@echo "make demo   bring up the demo graph and summarise the run"
	@echo "make test   run the whole test suite"
	@echo "make setup  only install and build (done by demo and test)"

setup:
	@./scripts/setup.sh

demo: setup
	@$(ENV) python -m fish_bringup.nodes.demo

test: setup
	@$(ENV) python -m pytest -p no:cacheprovider tests

lint: setup
	@$(ENV) ruff check ros_ws/src tests bench scripts

clean:
	rm -rf ros_ws/build ros_ws/install ros_ws/log
