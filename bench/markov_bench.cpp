// Benchmarks of the dynamics as Markov chains (solvers/markov/): the exact end
// distributions of random-order best response over the paper's study and at its largest
// N, and the logit-response chain of a game of a million profiles.
#include <benchmark/benchmark.h>
#include <sys/resource.h>

#include "model/generator.hpp"
#include "solvers/markov/random_order.hpp"
#include "solvers/markov/vehicle_dynamics.hpp"

namespace {

using namespace platoon;

double peak_rss_mib() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_maxrss) / 1024.0;
}

Game paper(int vehicles, double alpha, std::uint64_t seed) {
  GeneratorOptions o;
  o.vehicles = vehicles;
  o.alpha = alpha;
  o.seed = seed;
  return Game(generate_instance(o));
}

/// The paper's 1,600 instances (N = 10, alpha 0..1500 step 100, seeds 1..100), each's exact
/// end distribution with the probability of ending at max Phi, on one thread.
void BM_RandomOrderPaperStudy(benchmark::State& state) {
  std::vector<Game> games;
  for (int alpha = 0; alpha <= 1500; alpha += 100) {
    for (int seed = 1; seed <= 100; ++seed) games.push_back(paper(10, alpha, static_cast<std::uint64_t>(seed)));
  }
  const SolverEntry solver = random_order_solver();
  double states = 0, largest = 0, ends = 0;
  for (auto _ : state) {
    states = largest = ends = 0;
    for (const Game& game : games) {
      const Result r = solver.solve(game, Options{});
      const auto* d = r.report_as<EndDistributionReport>();
      if (r.status != Status::equilibrium || d == nullptr) state.SkipWithError("not solved");
      states += static_cast<double>(d->distribution.reachable);
      largest = std::max(largest, static_cast<double>(d->distribution.reachable));
      ends += static_cast<double>(d->distribution.ends.size());
    }
  }
  state.counters["instances"] = static_cast<double>(games.size());
  state.counters["mean_profiles"] = states / static_cast<double>(games.size());
  state.counters["max_profiles"] = largest;
  state.counters["mean_ends"] = ends / static_cast<double>(games.size());
}
BENCHMARK(BM_RandomOrderPaperStudy)
    ->Unit(benchmark::kSecond)
    ->Iterations(1)
    ->Repetitions(3)
    ->ReportAggregatesOnly(true);

/// One instance of N vehicles at alpha 1500 (seed 1), with a 60 s limit.
void BM_RandomOrderAlpha1500(benchmark::State& state) {
  const Game game = paper(static_cast<int>(state.range(0)), 1500, 1);
  Options options;
  options.limits.time_seconds = 60;
  options.limits.memory_bytes = std::size_t{8} << 30;
  Result result;
  for (auto _ : state) result = random_order_solver().solve(game, options);
  const auto* d = result.report_as<EndDistributionReport>();
  state.counters["solved"] = result.status == Status::equilibrium ? 1 : 0;
  state.counters["profiles"] = d ? static_cast<double>(d->distribution.reachable) : 0;
  state.counters["ends"] = d ? static_cast<double>(d->distribution.ends.size()) : 0;
  state.counters["peak_rss_MiB"] = peak_rss_mib();
}
BENCHMARK(BM_RandomOrderAlpha1500)->DenseRange(12, 20, 2)->Unit(benchmark::kSecond)->Iterations(1);

/// The logit-response chain of N = 9, alpha 1500, seed 5 (1,080,000 profiles) at beta 1:
/// stationary distribution (detailed balance, every edge checked) and the hitting time.
void BM_LogitMillionProfiles(benchmark::State& state) {
  const Game game = paper(9, 1500, 5);
  LogitDynamics d;
  for (auto _ : state) {
    StopWatch watch(Limits{0, 0, std::size_t{4} << 30}, nullptr);
    d = logit_dynamics(game, game.preferred_profile(), {1.0}, LogitSettings{}, watch);
    if (d.points.size() != 1 || !d.points[0].stationary_accurate || !d.points[0].hitting_accurate) {
      state.SkipWithError("not solved");
    }
  }
  state.counters["profiles"] = static_cast<double>(d.profiles);
  state.counters["transitions"] = static_cast<double>(d.transitions);
  state.counters["cg_steps"] = d.points.empty() ? 0 : static_cast<double>(d.points[0].iterations);
  state.counters["peak_rss_MiB"] = peak_rss_mib();
}
BENCHMARK(BM_LogitMillionProfiles)->Unit(benchmark::kSecond)->Iterations(1)->Repetitions(3)->ReportAggregatesOnly(true);

}  // namespace
