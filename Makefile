# Thin wrapper: `make run` and `make test` are the two commands README opens with. Each
# target builds only what it needs: `run` the command, `test` the command and the tests,
# `bench` the benchmarks.
BUILD ?= build
JOBS ?= 2

.PHONY: deps configure build python install docs run example test bench bench-python limits distributed clean

deps:
	bash scripts/install-deps.sh

# Every engine forced on: a machine that lacks one fails here, not by leaving it out.
configure: deps
	cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release -DPLATOON_WITH_MPI=ON -DPLATOON_WITH_PYTHON=ON

build: configure
	cmake --build $(BUILD) -j$(JOBS) --target platoon

# The Python module in $(BUILD)/python (PYTHONPATH=$(BUILD)/python /usr/bin/python3).
python: configure
	cmake --build $(BUILD) -j$(JOBS) --target platoon _platoon

# The command, its plot scripts and the Python module under PREFIX (default /usr/local).
PREFIX ?= /usr/local
install: python
	cmake --install $(BUILD) --prefix $(PREFIX)

# The manual: generated pages from the built program, then mkdocs --strict into $(BUILD)/site.
docs: python
	/usr/bin/python3 scripts/build_docs.py $(BUILD)

STUDY_OUT ?= study-out

# The main job: the paper's study (1,600 instances x 5 solvers), CSVs, tables and plots.
run: build
	$(BUILD)/platoon study --output $(STUDY_OUT)
	@cat $(STUDY_OUT)/summary.md
	@echo "(the whole table above is $(STUDY_OUT)/summary.md; every row is in $(STUDY_OUT)/runs.csv)"

# The paper's 5-vehicle convergence example, printed readably.
example: build
	$(BUILD)/platoon solve instances/paper-5-vehicles.json --trace --format text

# A run with no tests fails, and so does a skipped test not listed in tests/intended-skips.txt.
test: configure
	cmake --build $(BUILD) -j$(JOBS) --target platoon platoon_tests
	ctest --test-dir $(BUILD) --output-on-failure -j$(JOBS) --no-tests=error --output-junit $(abspath $(BUILD))/ctest.xml
	/usr/bin/python3 scripts/check_skips.py $(BUILD)/ctest.xml tests/intended-skips.txt

# Google Benchmark: every registered solver over N, plus the dynamics at scale; then the plot.
bench: configure
	cmake --build $(BUILD) -j$(JOBS) --target platoon_bench
	$(BUILD)/bench/platoon_bench --benchmark_filter='BM_Solver' --benchmark_out=$(BUILD)/bench.json --benchmark_out_format=json
	/usr/bin/python3 bench/plot_bench.py $(BUILD)/bench.json $(BUILD)/bench-runtime

# The Python module's goals: calls against the command, fixed cost, enumerate and a study loop.
bench-python: configure
	cmake --build $(BUILD) -j$(JOBS) --target _platoon platoon platoon_bench
	PYTHONPATH=$(BUILD)/python /usr/bin/python3 bench/python_bench.py --build $(BUILD)

# Requested against actual stop time and peak memory per solver (docs/benchmarks.md's limits table).
limits: build
	bash bench/limits.sh $(BUILD)

# MPI ranks and shards against one process (the tables of docs/guide/clusters.md).
distributed: build
	/usr/bin/python3 bench/distributed.py $(BUILD)

clean:
	rm -rf $(BUILD) $(STUDY_OUT)
