# skyfix — the two commands: `make demo` and `make test`. Every target installs what is
# missing (scripts/install-deps.sh), configures, builds and runs.
#
#   make demo                  a simulated GNSS-denied flight through visual GPS, odometry and fusion: summary and picture
#   make test                  build everything and run every test (what CI runs)
#   make test-long             the long accuracy runs (label `long`, ~16 min): not in `make test`
#   make test-slurm            a map built as a Slurm job array on a one-node cluster on 127.0.0.1 (installs Slurm; ~1 min)
#   make test-asan             the unit, engine, plugin and CLI tests under ASan+UBSan (build-asan/)
#   make test-tsan             the engine and realtime executor tests under ThreadSanitizer (build-tsan/)
#   make fuzz                  each libFuzzer target for FUZZ_SECONDS (20), clang build in build-fuzz/ (not in CI)
#   make soak                  a one-hour simulated flight in the realtime executor at speed 10 (~7 min)
#   make live-run              10 min of flight at 10 Hz on one core: a video file, gpsd, the health report (~14 min)
#   make live-run-mavlink      the same flight with its IMU, attitude, baro and GNSS from an autopilot stand-in over MAVLink (~14 min)
#   make bench                 micro benchmarks; figures go to docs/results.md by hand
#   make install PREFIX=/opt/skyfix
#   make docs                  regenerate docs/plugins.md, simulate.md, bench.md, georef.md and swarm.md from the code
BUILD ?= build
ASAN_BUILD ?= build-asan
TSAN_BUILD ?= build-tsan
FUZZ_BUILD ?= build-fuzz
FUZZ_SECONDS ?= 20
FUZZ_SEED ?= 1
PREFIX ?= /usr/local
JOBS ?= $(shell nproc)
BUILD_TYPE ?= RelWithDebInfo
CMAKE_FLAGS ?=

.PHONY: all deps configure build test test-slurm test-long test-asan test-tsan fuzz soak live-run live-run-mavlink demo bench install docs clean swarm-trial

all: build

deps:
	@scripts/install-deps.sh

configure: deps
	@if [ ! -f $(BUILD)/build.ninja ]; then \
	  cmake -S . -B $(BUILD) -G Ninja -DCMAKE_BUILD_TYPE=$(BUILD_TYPE) -DCMAKE_INSTALL_PREFIX=$(PREFIX) -DSKYFIX_WERROR=ON $(CMAKE_FLAGS); fi

build: configure
	cmake --build $(BUILD) -j $(JOBS)

# Tests labelled `realtime` pace themselves on the wall clock: they run after the others,
# one at a time, so that no other test takes their cores. Tests labelled `long` are the long
# accuracy runs: `make test-long`.
test: build
	cd $(BUILD) && ctest --output-on-failure -j $(JOBS) --timeout 900 -LE 'realtime|long'
	cd $(BUILD) && ctest --output-on-failure --timeout 900 -L realtime

# A map built as a 4-task Slurm job array and a merge, on a one-node cluster on 127.0.0.1,
# against the one-process build (scripts/slurm/test-db-build.sh). Slurm and munge come from
# their own installer, not install-deps: only map builders need them.
test-slurm: build
	@scripts/slurm/install-slurm.sh
	scripts/slurm/test-db-build.sh

test-long: build
	cd $(BUILD) && ctest --output-on-failure -j $(JOBS) --timeout 1800 -L long

test-asan: deps
	@if [ ! -f $(ASAN_BUILD)/build.ninja ]; then \
	  cmake -S . -B $(ASAN_BUILD) -G Ninja -DCMAKE_BUILD_TYPE=Debug -DSKYFIX_SANITIZE=ON -DSKYFIX_BUILD_BENCH=OFF; fi
	cmake --build $(ASAN_BUILD) -j $(JOBS)
	cd $(ASAN_BUILD) && ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
	  ctest --output-on-failure -j $(JOBS) -L 'unit|engine|plugins|cli' --timeout 900  # SKYFIX_SANITIZE_LABELS (cmake/SkyfixHelpers.cmake)

# ThreadSanitizer over what runs threads: the graph engine (input states, feedback loops), both
# executors with their worker pools and source threads, run_graphs, and the UDP link; only the
# io and testkit plugins they load are built. Any report fails the run (halt_on_error).
TSAN_TESTS := core_test engine_test
test-tsan: deps
	@if [ ! -f $(TSAN_BUILD)/build.ninja ]; then \
	  cmake -S . -B $(TSAN_BUILD) -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSKYFIX_TSAN=ON -DSKYFIX_BUILD_BENCH=OFF; fi
	cmake --build $(TSAN_BUILD) -j $(JOBS) --target $(TSAN_TESTS) skyfix_plugin_io skyfix_plugin_testkit
	cd $(TSAN_BUILD) && for t in $(TSAN_TESTS); do \
	  echo "== $$t under ThreadSanitizer"; \
	  TSAN_OPTIONS="halt_on_error=1 second_deadlock_stack=1" SKYFIX_PLUGIN_PATH=$$(pwd)/test/plugins/good \
	    SKYFIX_LOG_LEVEL=warn ./bin/$$t --gtest_brief=1 || exit 1; done

# libFuzzer (clang) over every parser of outside data: the config loader and validator, CSV
# logs, ULog, EXIF/XMP, NMEA (with the encoder's round trip), udp_source datagrams and the
# tile database. New inputs go to $(FUZZ_BUILD)/corpus/<target>, a failing input to
# $(FUZZ_BUILD)/crashes/; copy it into fuzz/regressions/<target>/ and `make test` replays it.
# FUZZ_SEED fixes libFuzzer's random seed (1: CI's short runs start the same way each time);
# FUZZ_SEED=0 draws one per run, for long runs.
FUZZ_TARGETS := config csv ulog photo_metadata nmea link tile_db
fuzz: deps
	@if [ ! -f $(FUZZ_BUILD)/build.ninja ]; then \
	  CC=clang CXX=clang++ cmake -S . -B $(FUZZ_BUILD) -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSKYFIX_FUZZ=ON \
	    -DSKYFIX_BUILD_TESTS=OFF -DSKYFIX_BUILD_BENCH=OFF; fi
	cmake --build $(FUZZ_BUILD) -j $(JOBS) --target skyfix_fuzz
	@for t in $(FUZZ_TARGETS); do \
	  echo "== fuzz $$t for $(FUZZ_SECONDS) s"; \
	  mkdir -p $(FUZZ_BUILD)/corpus/$$t $(FUZZ_BUILD)/crashes; \
	  $(FUZZ_BUILD)/bin/$${t}_fuzz -max_total_time=$(FUZZ_SECONDS) -seed=$(FUZZ_SEED) -print_final_stats=1 \
	    -artifact_prefix=$(FUZZ_BUILD)/crashes/$$t- $(FUZZ_BUILD)/corpus/$$t fuzz/corpus/$$t 2>$(FUZZ_BUILD)/$$t.log \
	    || { tail -60 $(FUZZ_BUILD)/$$t.log; echo "fuzz: $$t failed; the input is in $(FUZZ_BUILD)/crashes/"; exit 1; }; \
	  grep -E "^stat::number_of_executed_units|^stat::peak_rss_mb|^#[0-9]+ *DONE" $(FUZZ_BUILD)/$$t.log | tr '\n' ' '; echo; \
	done

# One hour of simulated flight through visual GPS, odometry and fusion in the realtime executor
# at speed 10 (about 6 minutes, plus 1.5 to simulate it once): memory, queues, drops, lateness.
soak: build
	scripts/soak.sh $(BUILD)

# Ten minutes of flight at 10 Hz on one core with live sources: video_capture on a recorded video,
# GNSS through a real gpsd on loopback, the health report in a CSV (about 14 minutes).
live-run: build
	scripts/live_run.sh $(BUILD)

live-run-mavlink: build
	scripts/live_run_mavlink.sh $(BUILD)

# The main job: a 3-minute simulated flight, GNSS lost for 2 minutes and then spoofed, through
# visual GPS, odometry and fusion; a ten-second summary and a picture (out/demo/).
demo: build
	$(BUILD)/bin/skyfix simulate configs/sim/demo.toml
	$(BUILD)/bin/skyfix run configs/demo.toml
	@echo
	$(BUILD)/bin/skyfix report --dataset out/sim/demo --fused out/demo/fused.csv --gnss out/demo/gnss.csv --vgps out/demo/vgps.csv
	@echo "track for GIS tools: out/demo/fused.geojson (QGIS), out/demo/fused.kml (Google Earth)"

# The swarm paper's trial, simulated, and three followers over lossy links (docs/swarm.md,
# figures in docs/results.md): about 6 minutes.
swarm-trial: build
	$(BUILD)/bin/skyfix simulate configs/swarm/mapping.toml
	$(BUILD)/bin/skyfix db prepare --force configs/swarm/db_prepare.toml
	$(BUILD)/bin/skyfix swarm configs/swarm/zpath.toml
	$(BUILD)/bin/skyfix swarm configs/swarm/three.toml

bench: build
	$(BUILD)/bin/engine_bench --benchmark_counters_tabular=true

install: build
	cmake --install $(BUILD) --prefix $(PREFIX)

docs: build
	env -u SKYFIX_PLUGIN_PATH $(BUILD)/bin/skyfix describe --all --markdown > docs/plugins.md
	sed -i '/^<!-- generated: skyfix describe simulate --markdown -->$$/q' docs/simulate.md
	$(BUILD)/bin/skyfix describe simulate --markdown >> docs/simulate.md
	sed -i '/^<!-- generated: skyfix describe bench --markdown -->$$/q' docs/bench.md
	$(BUILD)/bin/skyfix describe bench --markdown >> docs/bench.md
	sed -i '/^<!-- generated: skyfix describe georef --markdown -->$$/q' docs/georef.md
	$(BUILD)/bin/skyfix describe georef --markdown >> docs/georef.md
	sed -i '/^<!-- generated: skyfix describe db-prepare --markdown -->$$/q' docs/swarm.md
	$(BUILD)/bin/skyfix describe db-prepare --markdown >> docs/swarm.md
	printf '## `skyfix swarm` configuration\n\nEvery key, from the code (`skyfix describe swarm`):\n\n<!-- generated: skyfix describe swarm --markdown -->\n' >> docs/swarm.md
	$(BUILD)/bin/skyfix describe swarm --markdown >> docs/swarm.md

clean:
	rm -rf $(BUILD) $(ASAN_BUILD)
