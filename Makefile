# Each target does all of its own set-up on a fresh Debian 12 machine (as root): packages,
# configure, build. BUILD_DIR and JOBS may be overridden.
BUILD_DIR ?= build
# make's "Entering directory" lines would drown the demo's own output.
MAKEFLAGS += --no-print-directory
JOBS ?= $(shell nproc)
CMAKE_FLAGS ?=

.PHONY: all deps configure build demo test test-sanitize fuzz bless bench clean

all: build

deps:
	@bash scripts/install-deps.sh

configure: deps
	@cmake -S . -B $(BUILD_DIR) -DCMAKE_BUILD_TYPE=Release $(CMAKE_FLAGS) >/dev/null

build: configure
	@cmake --build $(BUILD_DIR) -j $(JOBS) -- --no-print-directory

# The demo builds only what it runs, the kiln command and its image module, with the compiler's
# lines in a log (shown when the build fails), so what is printed is the demo's own output.
demo: configure
	@echo "demo: building kiln (log: $(BUILD_DIR)/demo-build.log)"
	@cmake --build $(BUILD_DIR) -j $(JOBS) --target kiln kiln_image_oiio > $(BUILD_DIR)/demo-build.log 2>&1 \
	  || { cat $(BUILD_DIR)/demo-build.log; exit 1; }
	@bash scripts/demo.sh $(BUILD_DIR)/bin/kiln out

test: build
	@cd $(BUILD_DIR) && ctest --output-on-failure -j $(JOBS)

test-sanitize: deps
	@cmake -S . -B build-sanitize -DCMAKE_BUILD_TYPE=RelWithDebInfo -DKILN_SANITIZE=ON -DKILN_BUILD_BENCH=OFF >/dev/null
	@cmake --build build-sanitize -j $(JOBS)
	@cd build-sanitize && ctest --output-on-failure -j $(JOBS)

# Rewrites tests/regression/references from the current build (kiln test --bless) and prints
# what moved.
bless: build
	@$(BUILD_DIR)/bin/kiln test tests/regression/cases.json --bless --jobs $(JOBS) --out $(BUILD_DIR)/regression-failures

# FUZZ_SECONDS per target; crashes land in build-fuzz/crashes/<target>/.
FUZZ_SECONDS ?= 60
fuzz: deps
	@CXX=clang++ cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=RelWithDebInfo -DKILN_FUZZ=ON -DKILN_BUILD_TESTS=OFF -DKILN_BUILD_BENCH=OFF >/dev/null
	@cmake --build build-fuzz -j $(JOBS) --target fuzz_obj fuzz_ply fuzz_off fuzz_stl fuzz_gltf fuzz_glb fuzz_scene fuzz_png
	@bash scripts/fuzz.sh build-fuzz $(FUZZ_SECONDS)

bench: build
	@bash scripts/bench.sh $(BUILD_DIR)

clean:
	@rm -rf $(BUILD_DIR) build-sanitize build-fuzz out
