# Thin wrapper: `make run` and `make test` are the two commands README opens with.
BUILD ?= build
JOBS ?= 2

.PHONY: deps build run example test bench clean

deps:
	bash scripts/install-deps.sh

build: deps
	cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release
	cmake --build $(BUILD) -j$(JOBS)

STUDY_OUT ?= study-out

# The main job: the paper's study (1,600 instances x 5 solvers), CSVs, tables and plots.
run: build
	$(BUILD)/platoon study --output $(STUDY_OUT)
	@cat $(STUDY_OUT)/summary.md | head -40

# The paper's 5-vehicle convergence example, printed readably.
example: build
	$(BUILD)/platoon solve instances/paper-5-vehicles.json --trace --format text

test: build
	ctest --test-dir $(BUILD) --output-on-failure -j$(JOBS)

# Google Benchmark: every registered solver over N, plus the dynamics at scale; then the plot.
bench: build
	$(BUILD)/bench/platoon_bench --benchmark_filter='BM_Solver' --benchmark_out=$(BUILD)/bench.json --benchmark_out_format=json
	/usr/bin/python3 bench/plot_bench.py $(BUILD)/bench.json $(BUILD)/bench-runtime

clean:
	rm -rf $(BUILD) $(STUDY_OUT)
