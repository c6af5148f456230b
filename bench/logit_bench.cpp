// Benchmarks of the logit solver (solvers/logit/): the principal branch of the paper's
// set-up against N for both engines, and the 6-truck, 6-slot game Gambit's logit needs
// half a minute for (its time is measured by scripts/gambit_logit_check.py, by hand).
#include <benchmark/benchmark.h>

#include <algorithm>

#include "model/generator.hpp"
#include "solvers/logit/logit.hpp"

namespace {

using namespace platoon;

Game paper(int vehicles, double alpha, double window, std::uint64_t seed) {
  GeneratorOptions o;
  o.vehicles = vehicles;
  o.alpha = alpha;
  o.window = window;
  o.seed = seed;
  return Game(generate_instance(o));
}

void branch(benchmark::State& state, const Game& game, const std::string& engine,
            const std::string& linear_solver = "slot-blocks") {
  const SolverEntry solver = logit_solver();
  const auto& choices = solver.option("engine")->choices;
  if (std::find(choices.begin(), choices.end(), engine) == choices.end()) {
    state.SkipWithError("this build has no such logit engine");
    return;
  }
  Options options;
  options.values.set("engine", engine);
  if (engine == "path") options.values.set("linear-solver", linear_solver);
  options.limits.time_seconds = 120;
  Result result;
  for (auto _ : state) result = solver.solve(game, options);
  state.counters["ended"] = result.status == Status::equilibrium ? 1 : 0;
  state.counters["steps"] = static_cast<double>(result.stats.rounds);
}

/// The whole branch of the paper's set-up (alpha 1500, seed 1, window 500) at N vehicles.
void BM_LogitBranchPath(benchmark::State& state) {
  branch(state, paper(static_cast<int>(state.range(0)), 1500, 500, 1), "path");
}
BENCHMARK(BM_LogitBranchPath)
    ->Arg(5)
    ->Arg(10)
    ->Arg(20)
    ->Arg(50)
    ->Arg(100)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1)
    ->Repetitions(3)
    ->ReportAggregatesOnly(true);

/// The same with every system solved whole by UMFPACK (the slot blocks' baseline).
void BM_LogitBranchPathUmfpack(benchmark::State& state) {
  branch(state, paper(static_cast<int>(state.range(0)), 1500, 500, 1), "path", "umfpack");
}
BENCHMARK(BM_LogitBranchPathUmfpack)
    ->Arg(20)
    ->Arg(50)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1)
    ->Repetitions(3)
    ->ReportAggregatesOnly(true);

void BM_LogitBranchIpopt(benchmark::State& state) {
  branch(state, paper(static_cast<int>(state.range(0)), 1500, 500, 1), "ipopt");
}
BENCHMARK(BM_LogitBranchIpopt)
    ->Arg(5)
    ->Arg(10)
    ->Arg(20)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1)
    ->Repetitions(3)
    ->ReportAggregatesOnly(true);

/// The 6 x 6 game of the Gambit comparison: generate --vehicles 6 --alpha 200 --window 600.
void BM_LogitGambitGame(benchmark::State& state) { branch(state, paper(6, 200, 600, 1), "path"); }
BENCHMARK(BM_LogitGambitGame)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);

}  // namespace
