# bbn — the two commands a new user needs are `make demo` and `make test`.
MAKEFLAGS += --no-print-directory
BUILD ?= build
JOBS  ?= $(shell nproc)
OUT   ?= out/demo
PREFIX ?= /usr/local

# Sanitizer and fuzzing builds (clang++, their own build folders; see CMakeLists.txt).
CLANGXX        ?= clang++
SANITIZE_BUILD ?= build-sanitize
FUZZ_BUILD     ?= build-fuzz
FUZZ_SECONDS   ?= 60
SANITIZE_CMAKE ?=
# No benchmarks in the sanitizer build (speed is measured in Release; under ASan they would only
# add compile time to the CI run). The tests run under the sanitizers: the fast ones, every module
# has some (the slow ones, larger relaxation runs of what the fast ones check, would take too long
# under ASan: not even built).
# Left out (they still run in `make test`): the README tour, which reruns as one 4-minute test
# under ASan commands that the CLI tests run under the sanitizers one by one; the check that every
# documented command parses (19 s under ASan: process start-up, the parsing is fuzzed); and the
# two slowest comparison runs (38 s and 21 s: the same methods and metrics run one by one in
# other CLI tests under the sanitizers); and two anisotropic runs that repeat, at a size that takes
# 30-60 s under ASan, code the smaller anisotropic tests run under the sanitizers (the stretch of a
# relaxed set, the thread-count determinism of the darts); and the thread-count determinism checks
# (same bytes on 1 and 2 threads: a property of the Release build, 14-29 s each under ASan, while
# every code path they run is run under the sanitizers by the tests of its module).
SANITIZE_TESTS ?= -L fast -E '^(Readme\.TheTourRunsAsWritten|Readme\.EveryDocumentedCommandParses|MeshMethodsCli\.CompareWritesOneSheetAndEveryMethodsMeasures|Determinism\.CompareAnyThreadCount|AnisotropicRelaxation\.ConstantStretchSetsTheSpacingRatio|AnisotropicDarts\.SameSeedSameSamplesAnyThreadCount|Determinism\..*AnyThreadCount|DartFixed\.SameBytesOnOneAndTwoThreads)$$'
SANITIZER_LOGS  = $(abspath $(SANITIZE_BUILD))/sanitizer-logs
# halt_on_error: the first report ends the process; log_path: reports from the bbn processes the
# CLI tests start are collected too (a test may not look at their stderr); exitcode 23 tells a
# sanitizer's exit from bbn's own 1 and 2; tests/lsan.supp: leaks inside third-party libraries
# (libx264), not printed (print_suppressions=0) so that the log folder stays empty.
SANITIZER_ENV = \
  ASAN_OPTIONS=halt_on_error=1:detect_leaks=1:strict_string_checks=1:check_initialization_order=1:detect_stack_use_after_return=1:exitcode=23:log_path=$(SANITIZER_LOGS)/asan \
  UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1:exitcode=23:log_path=$(SANITIZER_LOGS)/ubsan \
  LSAN_OPTIONS=exitcode=23:suppressions=$(abspath tests/lsan.supp):print_suppressions=0

.PHONY: all deps deps-sanitize build python install demo test test-fast test-python test-sanitize fuzz bench format clean

all: build

deps:
	@scripts/install-deps

deps-sanitize:
	@scripts/install-deps --sanitize

build: deps
	@cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release >/dev/null
	@cmake --build $(BUILD) -j $(JOBS)

# The Python module alone, into $(BUILD)/python/bbn (PYTHONPATH=$(BUILD)/python python3 -c 'import bbn').
python: deps
	@cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release >/dev/null
	@cmake --build $(BUILD) -j $(JOBS) --target bbn_python
	@echo "python: $(BUILD)/python/bbn (PYTHONPATH=$(BUILD)/python)"

# The C++ library (libbbn.so), headers, CLI, CMake package and Python module under PREFIX
# (default /usr/local; DESTDIR is honoured).
install: deps
	@cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release -DCMAKE_INSTALL_PREFIX=$(PREFIX) >/dev/null
	@cmake --build $(BUILD) -j $(JOBS)
	@cmake --install $(BUILD)

demo: build
	@scripts/demo $(BUILD)/bbn $(OUT)

test: build
	@cd $(BUILD) && ctest --output-on-failure -j $(JOBS)

test-fast: build
	@cd $(BUILD) && ctest --output-on-failure -j $(JOBS) -L fast

test-python: build
	@cd $(BUILD) && ctest --output-on-failure -j $(JOBS) -L 'python|package'

# ASan + UBSan build (clang++) of the library, CLI and tests; runs the tests above under them.
test-sanitize: deps-sanitize
	@cmake -S . -B $(SANITIZE_BUILD) -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_COMPILER=$(CLANGXX) \
	  -DBBN_SANITIZE=ON -DBBN_BUILD_SLOW_TESTS=OFF -DBBN_BUILD_BENCH=OFF $(SANITIZE_CMAKE) >/dev/null
	@cmake --build $(SANITIZE_BUILD) -j $(JOBS)
	@rm -rf $(SANITIZER_LOGS) && mkdir -p $(SANITIZER_LOGS)
	@cd $(SANITIZE_BUILD) && $(SANITIZER_ENV) ctest --output-on-failure -j $(JOBS) $(SANITIZE_TESTS); \
	  rc=$$?; \
	  if [ -n "$$(ls -A $(SANITIZER_LOGS))" ]; then \
	    cat $(SANITIZER_LOGS)/*; echo "test-sanitize: sanitizer reports above (in $(SANITIZER_LOGS))" >&2; exit 1; \
	  fi; exit $$rc

# libFuzzer targets (tests/fuzz/): builds them and runs each for FUZZ_SECONDS on its corpus; fails
# if any finds a crash (reproducer in $(FUZZ_BUILD)/fuzz-work/<target>/).
fuzz: deps-sanitize
	@cmake -S . -B $(FUZZ_BUILD) -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_COMPILER=$(CLANGXX) \
	  -DBBN_FUZZ=ON >/dev/null
	@cmake --build $(FUZZ_BUILD) -j $(JOBS) --target bbn_fuzzers
	@tests/fuzz/run $(FUZZ_BUILD) $(FUZZ_SECONDS)

bench: build
	@scripts/bench $(BUILD)

format:
	@clang-format -i $$(git ls-files '*.hpp' '*.cpp')

clean:
	rm -rf $(BUILD) $(SANITIZE_BUILD) $(FUZZ_BUILD)
