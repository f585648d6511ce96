# rebsim top-level convenience targets. Each one installs missing Debian packages first.
#   make demo   run the main job on the built-in default: rebsim paper -> out/paper/
#   make test   build with -Werror and run all tests, then again under ASan + UBSan
#   make python build, then check that `import rebsim` finds the library (docs/python.md)
#   make fuzz   build the libFuzzer targets of fuzz/ with clang (ASan + UBSan) and their seed corpora
#   make fuzz-smoke   run every fuzz target for FUZZ_SECONDS (60) seconds, one after the other
JOBS ?= 2
BUILD ?= build
ASAN_BUILD ?= build-asan
FUZZ_BUILD ?= build-fuzz
FUZZ_SECONDS ?= 60
OUT ?= out/paper
# Debian's python3 (with python3-numpy ...); a python3 first on PATH (pyenv) may lack the modules
PYTHON ?= $(shell test -x /usr/bin/python3 && echo /usr/bin/python3 || echo python3)

.PHONY: all deps build demo test test-release test-asan bench python clean fuzz fuzz-smoke

all: build

deps:
	@sh scripts/install-deps.sh

build: deps
	cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=RelWithDebInfo -DREB_WERROR=ON > /dev/null
	cmake --build $(BUILD) -j $(JOBS)

demo: build
	@rm -rf $(OUT)
	@mkdir -p $(dir $(OUT))
	./$(BUILD)/rebsim paper -o $(OUT)
	@echo "rebsim: the paper's case study (built-in SYNTHETIC pulse) is in $(OUT)/:"
	@echo "        open $(OUT)/report.html (figures 3-21, numbers beside the paper's), or read $(OUT)/report.md"

# REB_REQUIRE_ORACLES=1: deps has installed python3 with numpy, scipy, h5py and pytest, so an oracle
# test that finds one missing fails instead of skipping (tests/support/oracle_skip.py)
test-release: build
	cd $(BUILD) && REB_REQUIRE_ORACLES=1 ctest --output-on-failure -j $(JOBS)

test-asan: deps
	cmake -S . -B $(ASAN_BUILD) -DCMAKE_BUILD_TYPE=Debug -DREB_WERROR=ON -DREB_SANITIZE=ON > /dev/null
	cmake --build $(ASAN_BUILD) -j $(JOBS)
	cd $(ASAN_BUILD) && REB_REQUIRE_ORACLES=1 ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 \
		ctest --output-on-failure -j $(JOBS)

test: test-release test-asan

python: build
	@PYTHONPATH=python $(PYTHON) -c 'import rebsim; print("rebsim " + rebsim.__version__ + " for Python, library " + rebsim.LIBRARY_PATH)'
	@echo "use it with: PYTHONPATH=python $(PYTHON) -c 'import rebsim'   (or pip install: docs/python.md)"
fuzz:
	@sh scripts/install-deps.sh --fuzz
	CC=clang-14 cmake -S . -B $(FUZZ_BUILD) -DCMAKE_BUILD_TYPE=RelWithDebInfo -DREB_FUZZ=ON -DBUILD_TESTING=OFF > /dev/null
	cmake --build $(FUZZ_BUILD) -j $(JOBS) --target fuzzers rebsim_cli fuzz_replay
	sh fuzz/make-seeds.sh $(FUZZ_BUILD)/rebsim $(FUZZ_BUILD)/seeds

fuzz-smoke: fuzz
	sh fuzz/run.sh $(FUZZ_BUILD) time $(FUZZ_SECONDS)

bench: build
	cmake --build $(BUILD) --target benchmarks -j $(JOBS)
	sh bench/run.sh $(BUILD)

clean:
	rm -rf $(BUILD) $(ASAN_BUILD) $(FUZZ_BUILD) out
