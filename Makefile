# tiltri: `make paper` and `make test` set everything up on a fresh machine.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.tiltri-installed
CORE_BUILD := build/core
CORE_ASAN := build/core-asan
FUZZ_DIR := build/fuzz
FUZZ_SECONDS ?= 60
EMBEDDED_DIR := build/embedded
JOBS ?= 2
SOURCES := $(shell find core src scenarios -type f \( -name '*.c' -o -name '*.h' -o -name '*.py' -o -name '*.toml' -o -name '*.csv' -o -name '*.json' -o -name CMakeLists.txt \)) \
           pyproject.toml CMakeLists.txt

# Debian packages a target needs and this machine lacks: installed with apt-get as root, or, without
# apt-get or root, one message naming them (the target then stops)
apt_install = if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null; then \
	  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $(1); \
	else echo "make $@: needs the Debian packages $(1); install them (apt-get install $(1), as root) and run it again" >&2; \
	  exit 1; fi

.PHONY: flight-gains docs paper test test-core test-asan test-py bench bench-peers fuzz embedded m7 contest browser clean

paper: $(STAMP)
	$(VENV)/bin/tiltri paper --out out/paper
	$(VENV)/bin/tiltri cases --out out/cases
	$(VENV)/bin/tiltri vehicle --out out/vehicle
	$(VENV)/bin/tiltri sensing --out out/sensing
	$(VENV)/bin/tiltri flight --out out/flight
	$(VENV)/bin/tiltri report out

# the C tests (Release, then under the sanitizers) run beside pytest, which keeps one core busy: on
# 2 cores the whole takes about pytest's time; niced, so that pytest's timed tests (a signal's workers
# gone within 2 s) keep their core; the C tests' log follows pytest's output
TEST_C_LOG := build/test-c.log
test: $(STAMP) browser
	@mkdir -p build
	@nice -n 10 $(MAKE) --no-print-directory test-core test-asan > $(TEST_C_LOG) 2>&1 & c=$$!; \
	  $(PY) -m pytest -q --durations=15; p=$$?; wait $$c; s=$$?; \
	  echo "--- C tests (ctest, Release and ASan+UBSan): $(TEST_C_LOG)"; tail -n 4 $(TEST_C_LOG); \
	  if [ $$s -ne 0 ]; then cat $(TEST_C_LOG); echo "make test: the C tests failed" >&2; fi; \
	  [ $$p -eq 0 ] && [ $$s -eq 0 ]

# the gains of Table 5 (docs/flight.md): every law tuned in the position flight stack on each airframe
FLIGHT_AIRFRAMES := tricopter_tail tilt_front tilt_all
flight-gains: $(STAMP)
	for af in $(FLIGHT_AIRFRAMES); do $(VENV)/bin/tiltri tune scenarios/contest_flight_$$af.toml \
	  --out $(CONTEST_OUT)/contest_flight_$$af && $(PY) -c "from tiltri.studies.flight import write_flight_gains as w; \
	  w('$(CONTEST_OUT)/contest_flight_'$$af'/tuned.json', 'scenarios/gains/flight_'$$af'.json')" || exit 1; done

# the key tables of docs/scenarios.md, from the core's parameter tables (tt_params.h)
docs: $(STAMP)
	$(PY) -m tiltri.docs_tables docs/scenarios.md

# the two shipped contests (docs/contest.md): every law tuned with the same budget, then compared
# on held-out scenarios; each resumes where it stopped. Then what docs/contest.md quotes (the
# leaderboard, the tuning and the per-run test results, not the figures) replaces CONTEST_DATA,
# against which tests/test_doc_numbers.py checks the page
CONTEST_OUT ?= out/contest
CONTEST_DATA ?= docs/data/contest
CONTEST_KEPT := leaderboard.csv tuned.json
contest: $(STAMP)
	$(VENV)/bin/tiltri contest scenarios/contest_paper.toml --out $(CONTEST_OUT)/contest_paper
	$(VENV)/bin/tiltri contest scenarios/contest_vehicle.toml --out $(CONTEST_OUT)/contest_vehicle
	$(VENV)/bin/tiltri report $(CONTEST_OUT)
	for c in contest_paper contest_vehicle; do rm -rf $(CONTEST_DATA)/$$c && mkdir -p $(CONTEST_DATA)/$$c/results \
	  && cp $(addprefix $(CONTEST_OUT)/$$c/,$(CONTEST_KEPT)) $(CONTEST_DATA)/$$c/ \
	  && cp $(CONTEST_OUT)/$$c/results/chunk-*.parquet $(CONTEST_DATA)/$$c/results/ || exit 1; done

# the C tests against the libraries the package installed (the same CMake build, not compiled twice)
test-core: $(STAMP)
	cmake -S core -B $(CORE_BUILD) -DCMAKE_BUILD_TYPE=Release -DTILTRI_PREBUILT="$$($(PY) -c \
	  "import importlib.util as u, pathlib; print(pathlib.Path(u.find_spec('tiltri').origin).parent / '_lib')")"
	cmake --build $(CORE_BUILD) -j $(JOBS)
	ctest --test-dir $(CORE_BUILD) --output-on-failure

# the same C tests (double and float) under AddressSanitizer + UndefinedBehaviorSanitizer
test-asan:
	cmake -S core -B $(CORE_ASAN) -DCMAKE_BUILD_TYPE=RelWithDebInfo -DTILTRI_SANITIZE=ON
	cmake --build $(CORE_ASAN) -j $(JOBS)
	ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1 \
	  ctest --test-dir $(CORE_ASAN) --output-on-failure

# libFuzzer on the step API, every target of core/fuzz, double and float, FUZZ_SECONDS each (clang from
# Debian's packages); the batch engines built as for the sanitizers' ctest (TT_BATCH_LIGHT: the same
# operations without forced inlining and unrolling, which took clang 3.6 minutes a build under the
# sanitizers)
fuzz:
	@command -v clang >/dev/null && test -n "$$(find /usr/lib/llvm-* -name 'libclang_rt.fuzzer-x86_64.a' 2>/dev/null)" \
	  || { $(call apt_install,clang libclang-rt-14-dev); }
	@set -e; for src in core/fuzz/fuzz_*.c; do t=$$(basename $$src .c); \
	  mkdir -p $(FUZZ_DIR)/corpus_$$t $(FUZZ_DIR)/corpus_$${t}_f32; \
	  clang -std=c99 -O1 -g -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all -Icore/include -Icore/tests -Icore/fuzz \
	    -DTT_BATCH_LIGHT=1 $$src core/src/*/*.c -lm -o $(FUZZ_DIR)/$$t; \
	  clang -std=c99 -O1 -g -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all -Icore/include -Icore/tests -Icore/fuzz \
	    -DTT_BATCH_LIGHT=1 -DTT_SINGLE_PRECISION $$src core/src/*/*.c -lm -o $(FUZZ_DIR)/$${t}_f32; \
	  $(FUZZ_DIR)/$$t -max_total_time=$(FUZZ_SECONDS) -print_final_stats=1 $(FUZZ_DIR)/corpus_$$t; \
	  $(FUZZ_DIR)/$${t}_f32 -max_total_time=$(FUZZ_SECONDS) -print_final_stats=1 $(FUZZ_DIR)/corpus_$${t}_f32; \
	done

# the controllers for a Cortex-M7 flight computer, float32, as a static library
ARM_CFLAGS := -mcpu=cortex-m7 -mfpu=fpv5-d16 -mfloat-abi=hard -mthumb -DTT_SINGLE_PRECISION -std=c99 -O2 \
  -fno-math-errno -ffunction-sections -fdata-sections -Wall -Wextra -Wpedantic -Wdouble-promotion -Werror -Icore/include
# exactly the flight folder of the core: every law, the allocator, filters and estimator
CONTROLLER_SOURCES := $(sort $(basename $(notdir $(wildcard core/src/flight/*.c))))
embedded:
	@command -v arm-none-eabi-gcc >/dev/null && test -f /usr/lib/arm-none-eabi/include/math.h \
	  || { $(call apt_install,gcc-arm-none-eabi libnewlib-arm-none-eabi); }
	mkdir -p $(EMBEDDED_DIR)
	for f in $(CONTROLLER_SOURCES); do arm-none-eabi-gcc $(ARM_CFLAGS) -c core/src/flight/$$f.c -o $(EMBEDDED_DIR)/$$f.o || exit 1; done
	arm-none-eabi-ar rcs $(EMBEDDED_DIR)/libtiltri_ctrl_m7.a $(addprefix $(EMBEDDED_DIR)/,$(addsuffix .o,$(CONTROLLER_SOURCES)))
	$(PYTHON) benchmarks/embedded_size.py $(EMBEDDED_DIR)

# the instruction count on the Cortex-M7 (docs/embedded.md): benchmarks/m7's bare-metal program linked
# against the library above (never into it) and newlib, for QEMU's mps2-an500, which count_m7.py runs
# (qemu-system-arm from Debian's packages, installed when missing); the library is rebuilt by `make
# embedded` first when a flight source or header is newer than it
M7_DIR := build/m7
ARM_ARCH := -mcpu=cortex-m7 -mfpu=fpv5-d16 -mfloat-abi=hard -mthumb
M7_LIB := $(EMBEDDED_DIR)/libtiltri_ctrl_m7.a
m7:
	@command -v qemu-system-arm >/dev/null || { $(call apt_install,qemu-system-arm); }
	@test -f $(M7_LIB) && test -z "$$(find core/src/flight core/include -name '*.[ch]' -newer $(M7_LIB))" \
	  || $(MAKE) --no-print-directory embedded
	mkdir -p $(M7_DIR)
	for f in count_m7 startup; do arm-none-eabi-gcc $(ARM_CFLAGS) -Icore/tests -Ibenchmarks/m7 \
	  -c benchmarks/m7/$$f.c -o $(M7_DIR)/$$f.o || exit 1; done
	arm-none-eabi-gcc $(ARM_ARCH) -c benchmarks/m7/calib.S -o $(M7_DIR)/calib.o
	arm-none-eabi-gcc $(ARM_ARCH) -nostartfiles -T benchmarks/m7/m7.ld $(addprefix $(M7_DIR)/,startup.o count_m7.o calib.o) \
	  $(M7_LIB) -lm -lc -lgcc -o $(M7_DIR)/count_m7.elf

# headless Chromium and its WebDriver (Debian's packages), for the report's browser test
CHROMIUM ?= /usr/bin/chromium
CHROMEDRIVER ?= /usr/bin/chromedriver
browser:
	@test -x $(CHROMIUM) && test -x $(CHROMEDRIVER) \
	  || { $(call apt_install,chromium chromium-driver); }

test-py: $(STAMP) browser
	$(PY) -m pytest -q

# every benchmark (benchmarks/README.md) runs, even after one has missed its target; each that
# missed a target or could not run is noted in build/bench-missed, and the target fails at the end
BENCH_MISSED := build/bench-missed
bench: $(STAMP)
	@mkdir -p build && rm -f $(BENCH_MISSED)
	$(MAKE) --no-print-directory embedded || echo embedded_size >> $(BENCH_MISSED)
	$(PY) benchmarks/bench_paper.py || echo bench_paper >> $(BENCH_MISSED)
	$(PY) benchmarks/bench_campaign.py || echo bench_campaign >> $(BENCH_MISSED)
	$(PY) benchmarks/bench_vehicle.py || echo bench_vehicle >> $(BENCH_MISSED)
	$(PY) benchmarks/bench_world.py || echo bench_world >> $(BENCH_MISSED)
	$(PY) benchmarks/bench_sensing.py || echo bench_sensing >> $(BENCH_MISSED)
	$(PY) benchmarks/bench_nav.py || echo bench_nav >> $(BENCH_MISSED)
	$(PY) benchmarks/bench_gym.py || echo bench_gym >> $(BENCH_MISSED)
	$(PY) benchmarks/bench_userlaw.py || echo bench_userlaw >> $(BENCH_MISSED)
	$(PY) benchmarks/bench_trajectory.py || echo bench_trajectory >> $(BENCH_MISSED)
	cmake -S benchmarks -B build/bench -DCMAKE_BUILD_TYPE=Release && cmake --build build/bench -j $(JOBS) \
	  || echo "bench_step (build)" >> $(BENCH_MISSED)
	build/bench/bench_step || echo bench_step >> $(BENCH_MISSED)
	build/bench/bench_step_f32 || echo bench_step_f32 >> $(BENCH_MISSED)
	$(PY) benchmarks/bench_batch.py build/bench || echo bench_batch >> $(BENCH_MISSED)
	$(PY) benchmarks/bench_batch_memory.py || echo bench_batch_memory >> $(BENCH_MISSED)
	$(PY) benchmarks/bench_batch_vehicle.py || echo bench_batch_vehicle >> $(BENCH_MISSED)
	$(PYTHON) benchmarks/count_step.py build/bench || echo count_step >> $(BENCH_MISSED)
	$(MAKE) --no-print-directory m7 && $(PYTHON) benchmarks/count_m7.py $(M7_DIR)/count_m7.elf \
	  || echo count_m7 >> $(BENCH_MISSED)
	@if test -s $(BENCH_MISSED); then echo "bench: MISSED or not run:" $$(cat $(BENCH_MISSED)); exit 1; fi
	@echo "bench: every target met"

# tiltri beside a peer simulator, crazyflow (a JAX quadrotor simulator), world-steps per second on one
# core each at 1 and 1024 worlds (benchmarks/peers/README.md); not part of `make bench` or `make test`.
# crazyflow and JAX live in their own venv, never in $(VENV); about 7 minutes
PEERS_VENV := build/peers-venv
PEERS_STAMP := $(PEERS_VENV)/.crazyflow-0.4.0
PEERS_PACKAGES := crazyflow==0.4.0 jax==0.10.1 jaxlib==0.10.1
bench-peers: $(STAMP) $(PEERS_STAMP)
	OMP_NUM_THREADS=1 MKL_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 \
	  $(PY) benchmarks/peers/run.py --peer-python $(PEERS_VENV)/bin/python

$(PEERS_STAMP):
	$(PYTHON) -m venv $(PEERS_VENV)
	$(PEERS_VENV)/bin/python -m pip install --quiet --upgrade pip
	$(PEERS_VENV)/bin/python -m pip install --quiet $(PEERS_PACKAGES)
	touch $@

$(PY):
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip

$(STAMP): $(PY) $(SOURCES)
	$(PY) -m pip install --quiet ".[test]"
	touch $@

clean:
	rm -rf build out $(VENV)
