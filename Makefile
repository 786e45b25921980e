# One-command set-up and run. Every target installs what it needs first, idempotently:
# the venv is rebuilt only when a pin, an interface package or the package metadata changed
# (stamp files).

PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.stamp-installed
WHEELS := $(VENV)/.stamp-wheels
# The interface packages PyPI has no wheel of, built from their verbatim definitions
# (interfaces/<name>/README.md); each has its own stamp, build folder and log.
INTERFACES := nav2_msgs tf2_msgs bond map_msgs
INTERFACE_STAMPS := $(INTERFACES:%=$(VENV)/.stamp-%)
RESULTS ?= results
C_SOURCES := $(wildcard igwo_planner/*.c igwo_planner/*/*.c igwo_planner/*.h)

# ROS isolation: localhost discovery, logs inside the build tree, a fresh DDS domain per run
# (tests pick a fresh one per test on top of this).
export ROS_AUTOMATIC_DISCOVERY_RANGE ?= LOCALHOST
export ROS_LOG_DIR ?= $(CURDIR)/build/ros_log
export ROS_DOMAIN_ID ?= $(shell $(PYTHON) -c 'import random; print(random.SystemRandom().randint(1, 100))')
export MPLBACKEND ?= Agg

.PHONY: all install demo test lint bench lock clean

all: test

install: $(STAMP)

# The pinned wheels; then the interface packages built against them (see
# interfaces/*/README.md: no nav2_msgs, tf2_msgs, bond or map_msgs wheel exists on PyPI),
# installed into the venv itself (libraries in .venv/lib, Python in site-packages, ament
# index in .venv/share), where the wheels' bootstrapper already puts .venv/lib on the
# library path; then the package.
$(WHEELS): requirements.txt requirements-dev.txt constraints.txt
	@$(PYTHON) -c 'import sys; assert sys.version_info >= (3, 10), "Python >= 3.10 required"'
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --disable-pip-version-check 'pip==26.3'
	$(BIN)/pip install -q --disable-pip-version-check -r requirements-dev.txt -c constraints.txt
	touch $@

# One interface package: $* is its name; its definitions and build files are its sources.
.SECONDEXPANSION:
$(INTERFACE_STAMPS): $(VENV)/.stamp-%: $(WHEELS) \
		interfaces/wheel_include_dirs.cmake \
		$$(wildcard interfaces/$$*/CMakeLists.txt interfaces/$$*/package.xml interfaces/$$*/*/*)
	@missing=$$(for tool in cmake cc c++; do command -v $$tool > /dev/null || printf ' %s' $$tool; \
		done; $(BIN)/python -c "import os, sysconfig; os.path.isfile(os.path.join(\
		sysconfig.get_path('include'), 'Python.h')) or print(' Python.h', end='')"); \
		[ -z "$$missing" ] || { echo "make: building $* needs cmake, a C/C++ compiler" \
		"and the Python headers, not found:$$missing; install them (Debian/Ubuntu:" \
		"apt-get install cmake g++ python3-dev)" >&2; exit 1; }
	@echo "building $* (interfaces/$*) into $(VENV), log: $(VENV)/build-$*.log"
	@rm -rf build/$*
	@{ env -u CMAKE_PREFIX_PATH -u AMENT_PREFIX_PATH cmake -S interfaces/$* -B build/$* \
		-DCMAKE_BUILD_TYPE=Release -DBUILD_TESTING=OFF -DCMAKE_PREFIX_PATH=$(CURDIR)/$(VENV) \
		-DCMAKE_INSTALL_PREFIX=$(CURDIR)/$(VENV) -DPython3_EXECUTABLE=$(CURDIR)/$(BIN)/python \
		&& cmake --build build/$* --parallel $$(nproc) \
		&& cmake --install build/$*; } > $(VENV)/build-$*.log 2>&1 \
		|| { tail -n 30 $(VENV)/build-$*.log; echo "make: the $* build failed;" \
		"full log: $(VENV)/build-$*.log" >&2; exit 1; }
	touch $@

# The package, with its C extensions built in place (a C compiler and Python.h, checked above).
$(STAMP): $(INTERFACE_STAMPS) setup.py setup.cfg package.xml $(C_SOURCES)
	$(BIN)/pip install -q --disable-pip-version-check --no-deps --no-build-isolation -e . \
		> $(VENV)/install-package.log 2>&1 || { cat $(VENV)/install-package.log; exit 1; }
	@mkdir -p $(ROS_LOG_DIR)
	touch $@

demo: $(STAMP)
	$(BIN)/python demo/demo.py --out $(RESULTS)/demo

lint: $(STAMP)
	$(BIN)/ruff check .

# pytest dies with make (make's pid: test/conftest.py), and every node it starts with pytest.
test: export IGWO_TEST_PARENT_PID := $(shell echo $$PPID)
test: lint
	$(BIN)/python -m pytest test/ -q
	$(BIN)/python tools/check_install_tree.py

bench: $(STAMP)
	$(BIN)/python bench/optim.py --out $(RESULTS)/bench
	$(BIN)/python bench/planning.py --out $(RESULTS)/bench
	$(BIN)/python bench/node_latency.py --out $(RESULTS)/bench
	$(BIN)/python bench/costmap_update.py --out $(RESULTS)/bench --plot
	$(BIN)/python bench/mission.py --out $(RESULTS)/bench
	$(BIN)/python bench/replan.py --out $(RESULTS)/bench --report docs/results/replan.md
	$(BIN)/python bench/properties.py --out $(RESULTS)/bench --report docs/results/reliability.md
	$(BIN)/python bench/node_load.py --out $(RESULTS)/bench --report docs/results/reliability.md
	$(BIN)/python bench/mission_faults.py --out $(RESULTS)/bench --report docs/results/reliability.md
	$(BIN)/python bench/planners.py --out docs/results
	$(BIN)/python bench/cost.py --out docs/results
	$(BIN)/igwo-experiments benchmarks --runs 30 --shifted --equal-evaluations --ablation \
		--options-ablation --out $(RESULTS)/benchmarks
	$(BIN)/igwo-experiments maps --runs 30 --out $(RESULTS)/maps
	# The committed reports: markdown and figures (the raw JSON of every run stays in results/).
	cp $(RESULTS)/benchmarks/benchmarks.md $(RESULTS)/maps/maps.md docs/results/
	rm -rf docs/results/benchmarks_figures docs/results/maps_figures
	cp -r $(RESULTS)/benchmarks/benchmarks_figures $(RESULTS)/maps/maps_figures docs/results/
	mkdir -p docs/results/bench && cp $(RESULTS)/bench/*.json $(RESULTS)/bench/costmap_update.png \
		docs/results/bench/

# Regenerate the transitive lock after changing a pin (run in a venv made from the pins);
# the interface packages are built here, not wheels.
lock: $(STAMP)
	$(BIN)/pip freeze --exclude-editable | grep -v -e '^-e' $(INTERFACES:%=-e '^%==') \
		> constraints.txt

clean:
	rm -rf build install log $(RESULTS) *.egg-info
	find igwo_planner -name '*.so' -delete
