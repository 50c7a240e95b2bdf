# omnidp — top-level entry points. Every target installs missing Debian packages first.
BUILD_DIR ?= build
BUILD_TYPE ?= Release
JOBS ?= $(shell nproc)
DEMO_DIR ?= demo_data

ASAN_DIR ?= build-asan
TSAN_DIR ?= build-tsan
FUZZ_SECONDS ?= 60
WERROR ?= OFF

.PHONY: deps test-deps configure build test test-asan test-tsan fuzz format format-check demo bench clean

deps:
	@bash scripts/install-deps.sh

# What only the tests need (a browser, the pinned npm test tools); not installed by make demo.
test-deps:
	@bash scripts/install-deps.sh --test

configure: deps
	@cmake -S . -B $(BUILD_DIR) -DCMAKE_BUILD_TYPE=$(BUILD_TYPE) -DOMNIDP_WERROR=$(WERROR) >/dev/null

build: configure
	@cmake --build $(BUILD_DIR) -j $(JOBS)

test: test-deps build
	@cd $(BUILD_DIR) && ctest --output-on-failure -j $(JOBS)

# The whole suite under ASan + UBSan (leak check on), the threaded suites under TSan, and each
# fuzz_<parser> for FUZZ_SECONDS: clang builds in their own folders (scripts/sanitize.sh).
test-asan: test-deps
	@bash scripts/sanitize.sh asan $(ASAN_DIR) $(JOBS)

test-tsan: test-deps
	@bash scripts/sanitize.sh tsan $(TSAN_DIR) $(JOBS)

fuzz: test-deps
	@bash scripts/sanitize.sh fuzz $(ASAN_DIR) $(FUZZ_SECONDS)

# Every tracked C++ file as .clang-format has it: format rewrites them, format-check fails on a diff.
format: test-deps
	@bash scripts/format.sh

format-check: test-deps
	@bash scripts/format.sh --check

demo: build
	@$(BUILD_DIR)/apps/omnidp/omnidp demo --out $(DEMO_DIR)

bench: build
	@$(BUILD_DIR)/bench/bench_dataset --frames-out $(BUILD_DIR)/bench-frames.f32
	@/usr/bin/python3 bench/bench_h5py_write.py $(BUILD_DIR)/bench-frames.f32 $(BUILD_DIR)/hdf5-plugins
	@$(BUILD_DIR)/bench/bench_robot
	@$(BUILD_DIR)/bench/bench_robot_model
	@/usr/bin/python3 bench/bench_lidar.py $(BUILD_DIR)
	@$(BUILD_DIR)/bench/bench_teleop
	@$(BUILD_DIR)/bench/bench_sim
	@$(BUILD_DIR)/bench/bench_session
	@bash bench/bench_record.sh $(BUILD_DIR) 600 0
	@/usr/bin/python3 bench/bench_export.py $(BUILD_DIR)
	@/usr/bin/python3 bench/bench_policy.py $(BUILD_DIR)
	@$(BUILD_DIR)/apps/omnidp/omnidp sim --speed 0 --duration 10 --domain 199 --no-lidar-udp

clean:
	rm -rf $(BUILD_DIR) $(ASAN_DIR) $(TSAN_DIR)
