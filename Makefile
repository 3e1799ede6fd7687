# tangled: the two commands are `make demo` and `make test`; each installs what is
# missing (Debian packages listed in deps/debian-packages.txt) and builds first.
MAKEFLAGS += --no-print-directory
JOBS      ?= 2
BUILD     ?= build
BUILD_SAN ?= build-sanitize
BUILD_FUZZ ?= build-fuzz
FUZZ_SECONDS ?= 60
PACKAGES  := $(shell awk '!/^\#/ && NF == 1 {print $$1}' deps/debian-packages.txt)
FUZZ_PACKAGES := $(shell awk '!/^\#/ && $$2 == "fuzz" {print $$1}' deps/debian-packages.txt)
CMAKE_FLAGS ?=

.PHONY: all deps build test test-sanitize bench demo fuzz clean

all: build

# Installs only the packages that are missing. As root it runs apt-get itself (one
# `apt-get update` first); otherwise it prints the command to run.
deps:
	@missing=""; for p in $(PACKAGES) $(EXTRA_PACKAGES); do \
	  dpkg-query -W -f='$${Status}' $$p 2>/dev/null | grep -q 'install ok installed' || missing="$$missing $$p"; \
	done; \
	if [ -z "$$missing" ]; then echo "deps: all $(words $(PACKAGES) $(EXTRA_PACKAGES)) Debian packages present"; exit 0; fi; \
	echo "deps: missing:$$missing"; \
	if [ "$$(id -u)" -ne 0 ]; then \
	  echo "deps: not root; run: sudo apt-get update && sudo apt-get install -y --no-install-recommends$$missing"; exit 1; \
	fi; \
	export DEBIAN_FRONTEND=noninteractive; \
	apt-get update && apt-get install -y --no-install-recommends $$missing

build: deps
	cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release $(CMAKE_FLAGS)
	cmake --build $(BUILD) -j$(JOBS)

test: build
	cd $(BUILD) && ctest --output-on-failure -j$(JOBS)

test-sanitize: deps
	cmake -S . -B $(BUILD_SAN) -DCMAKE_BUILD_TYPE=RelWithDebInfo -DTANGLED_SANITIZE=ON $(CMAKE_FLAGS)
	cmake --build $(BUILD_SAN) -j$(JOBS)
	cd $(BUILD_SAN) && ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 \
	  UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 ctest --output-on-failure -j$(JOBS)

bench: build
	@for b in $(BUILD)/bench/*_bench; do echo "== $$b"; $$b --benchmark_repetitions=7 --benchmark_report_aggregates_only=true || exit 1; done

# The main job on the embedded default: the closed loop on an overhand knot in nylon
# rope (seed 0), a progress line per step, and the report in out/demo/report.html.
demo: build
	$(BUILD)/apps/tangled/tangled demo --out out/demo

# libFuzzer targets (clang); each runs FUZZ_SECONDS seconds.
fuzz:
	$(MAKE) deps EXTRA_PACKAGES="$(FUZZ_PACKAGES)"
	CC=clang CXX=clang++ cmake -S . -B $(BUILD_FUZZ) -DCMAKE_BUILD_TYPE=RelWithDebInfo -DTANGLED_FUZZ=ON $(CMAKE_FLAGS)
	cmake --build $(BUILD_FUZZ) -j$(JOBS) --target tangled_fuzzers
	@for f in $(BUILD_FUZZ)/fuzz/*_fuzzer; do \
	  n=$$(basename $$f); mkdir -p $(BUILD_FUZZ)/corpus/$$n; \
	  echo "== $$n for $(FUZZ_SECONDS) s"; \
	  $$f -max_total_time=$(FUZZ_SECONDS) -rss_limit_mb=2048 $(BUILD_FUZZ)/corpus/$$n fuzz/corpus/$$n || exit 1; \
	done

clean:
	rm -rf $(BUILD) $(BUILD_SAN) $(BUILD_FUZZ)
