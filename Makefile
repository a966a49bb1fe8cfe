# Quick start: `make demo` then `make test`. Both create .venv and install what they need.
PYTHON ?= python3
VENV ?= .venv
PY := $(VENV)/bin/python
PIP := $(VENV)/bin/pip
STAMP := $(VENV)/.installed-$(shell cat pyproject.toml Makefile | cksum | cut -d' ' -f1)
DEMO_OUT ?= runs/demo
# `make demo TRAIN=1` trains the fast PPO policy first instead of using the shipped one.
TRAIN ?=

.PHONY: demo test test-all lint format bench install clean

$(STAMP): pyproject.toml Makefile
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PIP) install --quiet --upgrade pip
	# torch 2.13.0 first: the CPU build on this machine's disk (an unpinned torch pulls CUDA).
	$(PIP) install --quiet torch==2.13.0
	$(PIP) install --quiet -e '.[sb3,plots,unrealcv,airsim,bench,dev]'
	rm -f $(VENV)/.installed-*
	touch $(STAMP)

install: $(STAMP)

demo: $(STAMP)
	$(PY) -m safeland.demo --out $(DEMO_OUT) $(if $(TRAIN),--train,)

# Two pytest workers (pytest-xdist, the dev extra): the suite is CPU-bound and this machine has 2 cores.
test: $(STAMP)
	$(PY) -m pytest -q -n 2

test-all: $(STAMP)
	$(PY) -m pytest -q -m ''

lint: $(STAMP)
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .

format: $(STAMP)
	$(VENV)/bin/ruff format .
	$(VENV)/bin/ruff check --fix .

bench: $(STAMP)
	$(PY) benchmarks/bench_env.py

clean:
	rm -rf $(VENV) runs .pytest_cache .ruff_cache
