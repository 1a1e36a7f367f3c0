# varimp: build, test, benchmark. The first run installs what is missing (tools/install-deps.sh).
#   make demo     paper 1's door experiment end to end: demonstrations -> GMM -> the three impedance cases
#                 and the intervention run, lock-step over real SocketCAN (inside User-Mode Linux where the
#                 kernel has no CAN), logged to LCM logs; summary table, out/door/report.md and figures
#   make experiments  paper 2's experiments (virtual fields, levels, carving, grinding): out/<experiment>/
#                 (make demo ENGINE=mujoco, make experiments ENGINE=mujoco: the same on MuJoCo, out/mujoco/)
#   make stance-study paper 1 over the demonstrator's stance: out/stance/report.md
#   make results-readme the README's results section from those reports
#   make engines-readme the README's cross-engine section (demo and experiments run with ENGINE=ode and =mujoco)
#   make          build everything into build/
#   make test     every test suite: C unit tests, Python tests, and the bus tests on real SocketCAN
#                 (inside User-Mode Linux where the kernel has no CAN) and udp_multicast (network namespace)
#   make bench    the benchmarks; JSON results under out/bench/
#   make franka-sim-test varimp-franka (the bridge to a Franka arm) against franky-sim, a simulator of the arm's
#                 network protocol on 127.0.0.1, with varimp_ctrl on the bus (also part of make test-bus)
#   make cross-m7 the control core on a Cortex-M7 (QEMU mps2-an500): golden vectors, sizes, instructions (out/bench/m7.json)
#   make cross-aarch64 varimp_ctrl for arm64 Linux, run under qemu-aarch64 in the door Case 1 closed loop, compared with the native one
#   make asan     the C tests under AddressSanitizer and UndefinedBehaviorSanitizer (build/asan/)
#   make teach    demonstrations -> GMM -> the model file and figures (out/teach/)
#   make install  PREFIX=/opt/varimp: the programs and their data (default PREFIX /usr/local); make deb: a .deb
#   make clean    remove build/ (keeps .venv)

SHELL := /bin/bash
.SHELLFLAGS := -euo pipefail -c
JOBS ?= $(shell nproc)
# sanitizer reports fail the run; leaks are reported at exit
export ASAN_OPTIONS := detect_leaks=1:abort_on_error=1
export UBSAN_OPTIONS := print_stacktrace=1:halt_on_error=1
VENV_PY := $(CURDIR)/.venv/bin/python
# the tools and the generated LCM types are installed into the venv (tools/install-deps.sh): no PYTHONPATH

.PHONY: format all deps build install deb test test-c test-py test-bus franka-sim-test fault-study bench cross-m7 cross-aarch64 asan fuzz valgrind teach demo experiments stance-study results-readme engines-readme clean

all: build

# the tree's formatting (.clang-format, ruff.toml), applied; make test checks it (tests/py/test_format.py)
format: deps
	@clang-format -i $$(git ls-files '*.c' '*.h' '*.cpp' '*.hpp')
	@.venv/bin/ruff format . && .venv/bin/ruff check --fix .

deps:
	@tools/install-deps.sh

build/build.ninja build/Makefile: CMakeLists.txt | deps
	@cmake -S . -B build -DVARIMP_PYTHON=$(VENV_PY) > build/cmake.log 2>&1 || { cat build/cmake.log; exit 1; }

build: deps build/Makefile
	@cmake --build build -j $(JOBS) > build/build.log 2>&1 || { cat build/build.log; echo "make: build failed (log: build/build.log)"; exit 1; }

# the programs and their data (share/varimp: DBC, URDF, configs, scenes, LCM types, the systemd unit)
PREFIX ?= /usr/local
install: build
	@cmake --install build --prefix $(PREFIX)

# a Debian package installing to /opt/varimp (build/packages/)
deb: build
	@cd build && cpack > cpack.log 2>&1 || { cat cpack.log; exit 1; }
	@ls build/packages/*.deb

# the suites one after the other, each after the build, also under make -j (they share the machine's cores
# and the bus tests time real-time reactions)
test: build
	@$(MAKE) --no-print-directory -j1 test-c test-py test-bus

test-c: build
	@echo "== C unit tests (ctest)"
	@ctest --test-dir build --output-on-failure --no-tests=error

test-py: build
	@echo "== Python tests (pytest, host)"
	@$(VENV_PY) -m pytest -q tests/py

test-bus: build
	@echo "== bus tests: udp_multicast and LCM udpm in a network namespace"
	@tests/run_isolated.sh --netns -- $(VENV_PY) -m pytest -q -rfER -p no:cacheprovider --color=no tests/bus -m "not socketcan"
	@echo "== bus tests: SocketCAN vcan0 (User-Mode Linux unless the host has vcan), udp_multicast, LCM udpm"
	@tests/run_isolated.sh --vcan -- $(VENV_PY) -m pytest -q -rfER -p no:cacheprovider --color=no tests/bus -m "not netns_only"

franka-sim-test: build
	@echo "== varimp-franka against franky-sim (the Franka protocol on 127.0.0.1), in a network namespace"
	@tests/run_isolated.sh --netns -- $(VENV_PY) -m pytest -q -rfER -s -p no:cacheprovider --color=no tests/bus/test_franka_sim.py

bench: build
	@mkdir -p out/bench
	@$(VENV_PY) -m varimp_tools.busload firmware/protocol/varimp.dbc --json out/bench/busload.json
	@build/bench/bench_codec > out/bench/codec.json.tmp && mv out/bench/codec.json.tmp out/bench/codec.json
	@cat out/bench/codec.json
	@$(VENV_PY) tests/bench/bench_teach.py out/bench/teach.json
	@tests/bench/bench_plant.sh out/bench/plant.json
	@$(VENV_PY) tests/bench/bench_anchors.py out/bench/plant_anchors.json
	@tests/bench/bench_closed_loop.sh out/bench/closed_loop.json
	@build/bench/bench_laws > out/bench/laws-c.json
	@$(VENV_PY) tests/bench/bench_reference.py out/bench/laws-c.json out/bench/laws.json; rc=$$?; rm -f out/bench/laws-c.json; \
	 echo "bench: results in out/bench/busload.json, codec.json, teach.json, plant.json, plant_anchors.json, closed_loop.json, laws.json"; \
	 $(VENV_PY) -m varimp_tools.strict_json check out/bench || rc=1; exit $$rc

# the control core cross-built for a Cortex-M7 and run on QEMU: the host writes golden vectors (the recorded
# closed-loop inputs through the core, tests/m7/golden_gen.cpp), the target replays and compares them
M7 := build/m7
cross-m7: build
	@mkdir -p $(M7)/gen
	@xz -dc tests/m7/door_case1.steps.xz > $(M7)/door.steps && xz -dc tests/m7/guided_s1_t1.steps.xz > $(M7)/guided.steps
	@build/tests/golden_gen tests/m7/door_case1.toml firmware/app/configs/paper2 $(M7)/door.steps $(M7)/guided.steps $(M7)/gen
	@cmake -S firmware/targets/m7 -B $(M7)/cmake -DCMAKE_TOOLCHAIN_FILE=$(CURDIR)/firmware/targets/m7/cortex-m7.cmake \
	  -DVARIMP_GEN=$(CURDIR)/build/gen -DVARIMP_GOLDEN=$(CURDIR)/$(M7)/gen > $(M7)/configure.log || { cat $(M7)/configure.log; exit 1; }
	@cmake --build $(M7)/cmake -j$(JOBS) > $(M7)/build.log || { tail -30 $(M7)/build.log; exit 1; }
	@$(VENV_PY) tests/m7/run_m7.py $(M7)/cmake out/bench/m7.json

# varimp_ctrl cross-built for arm64 Linux (static; LCM from its arm64 wheel), run under qemu-aarch64 against
# the x86-64 plant over udp_multicast in a network namespace: door Case 1, compared with the native controller
A64 := build/aarch64
cross-aarch64: build
	@tools/install-cross-deps.sh $(CURDIR)/$(A64)/lcm
	@cmake -S firmware/targets/aarch64 -B $(A64)/cmake -DCMAKE_TOOLCHAIN_FILE=$(CURDIR)/firmware/targets/aarch64/aarch64-linux-gnu.cmake \
	  -DVARIMP_GEN=$(CURDIR)/build/gen -DVARIMP_LCM_ARM64=$(CURDIR)/$(A64)/lcm > $(A64)/configure.log || { cat $(A64)/configure.log; exit 1; }
	@cmake --build $(A64)/cmake -j$(JOBS) > $(A64)/build.log 2>&1 || { tail -30 $(A64)/build.log; exit 1; }
	@tests/run_isolated.sh --netns -- $(VENV_PY) tests/aarch64/compare_door.py $(A64)/cmake/varimp_ctrl $(A64)/compare

asan: deps
	@cmake -S . -B build/asan -DVARIMP_PYTHON=$(VENV_PY) -DVARIMP_SANITIZE=ON > build/asan-cmake.log 2>&1 || { cat build/asan-cmake.log; exit 1; }
	@cmake --build build/asan -j $(JOBS) > build/asan/build.log 2>&1 || { cat build/asan/build.log; echo "make: asan build failed"; exit 1; }
	@echo "== C unit tests under ASan + UBSan"
	@ctest --test-dir build/asan --output-on-failure
	@echo "== bus tests with the sanitized programs (udp_multicast and LCM in a network namespace)"
	@# ASan cannot map its shadow memory inside User-Mode Linux, so the socketcan backend runs sanitized
	@# only where the host kernel has vcan (run_isolated.sh --vcan stays in a namespace there).
	@VARIMP_BIN_DIR=$(CURDIR)/build/asan/bin VARIMP_TESTBIN_DIR=$(CURDIR)/build/asan/tests \
	 tests/run_isolated.sh --netns -- $(VENV_PY) -m pytest -q -rfER -p no:cacheprovider --color=no tests/bus -m "not socketcan"

# 10 s lock-step closed loop with plant and controller under valgrind memcheck (errors and leaks fail it)
valgrind: build
	@tests/valgrind/closed_loop.sh

# libFuzzer targets (tests/fuzz; clang-14): FUZZ_SECONDS per target (default 600), FUZZ_JOBS at a time
fuzz: deps
	@tests/fuzz/run_fuzz.sh

# paper 1's teaching: default synthesised door demonstrations -> model file + figures in out/teach/
teach: build
	@$(VENV_PY) -m varimp_tools.teach --out out/teach

# DOOR_SCENE: any door scene file (radius, hinge offset, friction, ...)
DOOR_SCENE ?= sim_plant/scenes/door.toml
# ENGINE=mujoco: demo, experiments, stance-study and fault-study on the plant's MuJoCo engine (varimp_plant
# --engine), their reports under out/mujoco/ (ode, the default: under out/), so that both engines' results stand
# side by side
ENGINE ?= ode
OUT_ENGINE := $(if $(filter ode,$(ENGINE)),out,out/$(ENGINE))
# make demo AUTH_KEY=FILE: every run on authenticated frames (varimp-keygen FILE makes a key; keep FILE inside the
# project, e.g. out/demo.key: the door's runs run in User-Mode Linux, which sees the tree but not the host's /tmp)
AUTH := $(if $(AUTH_KEY),--auth-key $(abspath $(AUTH_KEY)))
demo: build
	@echo "== door experiment (paper 1): 3 cases + intervention, lock-step on vcan0, $(ENGINE) ($(OUT_ENGINE)/door/)"
	@tests/run_isolated.sh --vcan -- $(VENV_PY) -m varimp_tools.door_experiment run --scene $(DOOR_SCENE) --out $(OUT_ENGINE)/door --can socketcan:vcan0 --engine $(ENGINE) $(AUTH)
	@$(VENV_PY) -m varimp_tools.door_experiment report --out $(OUT_ENGINE)/door
	@echo "== paper 2, non-repetitive virtual field: off / velocity-based / adaptive, 6 subjects x 1 trial, $(ENGINE) ($(OUT_ENGINE)/demo_field_nonrep/; make experiments: $(OUT_ENGINE)/field_nonrep/)"
	@tests/run_isolated.sh --netns -- $(VENV_PY) -m varimp_tools.guided_experiment run --experiment field_nonrep --out $(OUT_ENGINE)/demo_field_nonrep --trials 1 --engine $(ENGINE) $(AUTH)
	@$(VENV_PY) -m varimp_tools.guided_experiment report --out $(OUT_ENGINE)/demo_field_nonrep
	@$(VENV_PY) -m varimp_tools.strict_json check $(OUT_ENGINE)/door $(OUT_ENGINE)/demo_field_nonrep

# delay and loss against passivity: paper 1's door (Case 1 at two LQR weights) and paper 2's field (off, adaptive)
# over a grid of state delay and frame loss, lock-step on shm buses with the link's fault model
# (out/faults/report.md, heatmap.png)
fault-study: build
	@$(VENV_PY) -m varimp_tools.fault_study run --out $(OUT_ENGINE)/faults --engine $(ENGINE)

# paper 2's experiments (6 subjects x 5 trials; the level sweeps with 1 subject), all their runs on one pool
# (guided_experiment all), each run's plant and controller on a shared-memory CAN bus of their own (no network:
# --bus udpmc inside tests/run_isolated.sh --netns gives the same logs); no .rrd per run: varimp-view --log ...
# --save makes one from a run's logs
EXPERIMENTS := field_nonrep field_rep levels_nonrep levels_rep carving grinding
# every experiment runs and reports; an experiment with invalid runs (listed in its report) fails make at the end
experiments: build
	@echo "== paper 2: $(EXPERIMENTS), $(ENGINE) ($(OUT_ENGINE)/<experiment>/)"
	@$(VENV_PY) -m varimp_tools.guided_experiment all --out $(OUT_ENGINE) --engine $(ENGINE) --allow-invalid
	@rc=0; for e in $(EXPERIMENTS); do \
	  $(VENV_PY) -m varimp_tools.guided_experiment report --out $(OUT_ENGINE)/$$e || rc=1; \
	done; exit $$rc

# paper 1 over the demonstrator's stance (body height, where they stand, elbow swivel): out/stance/report.md;
# each run on a shared-memory CAN bus of its own (no network)
stance-study: build
	@$(VENV_PY) -m varimp_tools.stance_study --out $(OUT_ENGINE)/stance --engine $(ENGINE)

# the README's results section and its figures (docs/results/), from the reports of make demo,
# make experiments and make stance-study
results-readme:
	@$(VENV_PY) -m varimp_tools.results_readme --out out --readme README.md --figures docs/results

# the README's cross-engine section: every claim's verdict on ODE (out/) and MuJoCo (out/mujoco/), from make demo and
# make experiments run with each ENGINE
engines-readme:
	@$(VENV_PY) -m varimp_tools.engine_table --out out --readme README.md

clean:
	rm -rf build
