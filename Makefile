# isodex: the two commands a new user needs are `make demo` and `make test`.
BUILD_DIR ?= build
SANITIZE_DIR ?= build-asan
JOBS      ?= 2
CMAKE_FLAGS ?= -DCMAKE_BUILD_TYPE=Release

.PHONY: all deps configure build test sanitize fuzz demo bench readme-picture clean

all: build

deps:
	@scripts/install-deps

configure: deps
	@cmake -S . -B $(BUILD_DIR) $(CMAKE_FLAGS) > /dev/null

build: configure
	@cmake --build $(BUILD_DIR) -j $(JOBS)

test: build
	@cd $(BUILD_DIR) && ctest --output-on-failure -j $(JOBS) --timeout 1500

# The data-path unit tests under AddressSanitizer and UBSan, in their own
# build folder (scripts/sanitize; docs/security.md lists them).
sanitize: deps
	@JOBS=$(JOBS) scripts/sanitize $(SANITIZE_DIR)

# Each fuzz target (fuzz/, clang + libFuzzer) for 60 s (FUZZ_SECONDS).
fuzz: build
	@scripts/fuzz $(BUILD_DIR)

demo: build
	@scripts/demo $(BUILD_DIR)

bench: build
	@scripts/bench $(BUILD_DIR)

readme-picture: build
	@scripts/readme-picture $(BUILD_DIR)

clean:
	rm -rf $(BUILD_DIR) $(SANITIZE_DIR)
