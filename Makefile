# One-command set-up and run. Every target installs what it needs first, idempotently:
# the venv is rebuilt only when a pin or the package metadata changed (stamp file).

PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.stamp-installed
RESULTS ?= results

# ROS isolation: localhost discovery, logs inside the build tree, a fresh DDS domain per run
# (tests pick a fresh one per test on top of this).
export ROS_AUTOMATIC_DISCOVERY_RANGE ?= LOCALHOST
export ROS_LOG_DIR ?= $(CURDIR)/build/ros_log
export ROS_DOMAIN_ID ?= $(shell $(PYTHON) -c 'import random; print(random.SystemRandom().randint(1, 100))')
export MPLBACKEND ?= Agg

.PHONY: all install demo test lint bench lock clean

all: test

install: $(STAMP)

$(STAMP): requirements.txt requirements-dev.txt constraints.txt setup.py setup.cfg package.xml
	@$(PYTHON) -c 'import sys; assert sys.version_info >= (3, 10), "Python >= 3.10 required"'
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --disable-pip-version-check 'pip==26.3'
	$(BIN)/pip install -q --disable-pip-version-check -r requirements-dev.txt -c constraints.txt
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
	$(BIN)/python bench/mission.py --out $(RESULTS)/bench
	$(BIN)/python bench/properties.py --out $(RESULTS)/bench --report docs/results/reliability.md
	$(BIN)/python bench/node_load.py --out $(RESULTS)/bench --report docs/results/reliability.md
	$(BIN)/python bench/mission_faults.py --out $(RESULTS)/bench --report docs/results/reliability.md
	$(BIN)/python bench/planners.py --out docs/results
	$(BIN)/igwo-experiments benchmarks --runs 30 --shifted --equal-evaluations --ablation \
		--options-ablation --out $(RESULTS)/benchmarks
	$(BIN)/igwo-experiments maps --runs 30 --out $(RESULTS)/maps
	# The committed reports: markdown and figures (the raw JSON of every run stays in results/).
	cp $(RESULTS)/benchmarks/benchmarks.md $(RESULTS)/maps/maps.md docs/results/
	rm -rf docs/results/benchmarks_figures docs/results/maps_figures
	cp -r $(RESULTS)/benchmarks/benchmarks_figures $(RESULTS)/maps/maps_figures docs/results/
	mkdir -p docs/results/bench && cp $(RESULTS)/bench/*.json docs/results/bench/

# Regenerate the transitive lock after changing a pin (run in a venv made from the pins).
lock: $(STAMP)
	$(BIN)/pip freeze --exclude-editable | grep -v '^-e' > constraints.txt

clean:
	rm -rf build install log $(RESULTS) *.egg-info
