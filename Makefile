# The two commands of the README, plus their steps. Thin on purpose: the build is CMake's.
#   make run   — set up, build, run the default launch file (launch_yaml/demo.yaml)
#   make test  — set up, build, run the whole CTest suite
#   make bench-report — build and run every benchmark (docs/performance.md)
BUILD_DIR  ?= build
BUILD_TYPE ?= RelWithDebInfo
JOBS       ?= $(shell nproc)
CMAKE_ARGS ?=
ARGS       ?=
DURATION   ?= 10

.PHONY: all setup configure build run test bench bench-report clean
all: build

setup:
	@scripts/setup.sh $(BUILD_DIR)

configure: setup
	@cmake -S . -B $(BUILD_DIR) -G Ninja -DCMAKE_BUILD_TYPE=$(BUILD_TYPE) $(CMAKE_ARGS) >/dev/null

build: configure
	@cmake --build $(BUILD_DIR) -j $(JOBS)

run: build
	@$(BUILD_DIR)/bin/corn launch launch_yaml/demo.yaml --duration $(DURATION) $(ARGS)

test: build
	@cd $(BUILD_DIR) && ctest --output-on-failure -j $(JOBS)

bench: build
	@cmake --build $(BUILD_DIR) --target benchmarks -j $(JOBS)

# Every benchmark in one run, outputs in bench_results/ (docs/performance.md); QUICK=1 for fewer rounds.
bench-report: build
	@scripts/bench_all.sh $(BUILD_DIR) bench_results $(if $(QUICK),--quick,)

clean:
	@rm -rf $(BUILD_DIR)
