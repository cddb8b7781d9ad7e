# tiltri: `make paper` and `make test` set everything up on a fresh machine.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.tiltri-installed
CORE_BUILD := build/core
JOBS ?= 2
SOURCES := $(shell find core src scenarios -type f \( -name '*.c' -o -name '*.h' -o -name '*.py' -o -name '*.toml' -o -name CMakeLists.txt \)) \
           pyproject.toml CMakeLists.txt

.PHONY: paper test test-core test-py bench clean

paper: $(STAMP)
	$(VENV)/bin/tiltri paper --out out/paper
	$(VENV)/bin/tiltri cases --out out/cases

test: test-core test-py

test-core:
	cmake -S core -B $(CORE_BUILD) -DCMAKE_BUILD_TYPE=Release
	cmake --build $(CORE_BUILD) -j $(JOBS)
	ctest --test-dir $(CORE_BUILD) --output-on-failure

test-py: $(STAMP)
	$(PY) -m pytest -q

bench: $(STAMP)
	$(PY) benchmarks/bench_paper.py
	$(PY) benchmarks/bench_campaign.py

$(PY):
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip

$(STAMP): $(PY) $(SOURCES)
	$(PY) -m pip install --quiet ".[test]"
	touch $@

clean:
	rm -rf build out $(VENV)
