// The network game's Algorithm 1 on corridor days (issue 44's goal: 10 hubs, 1,000 trucks
// a day, to an NE in under 10 s).
#include <benchmark/benchmark.h>

#include "model/network_generator.hpp"
#include "solvers/network/network_dynamics.hpp"

namespace {

using namespace platoon;

void BM_NetworkAlgorithmOneCorridor(benchmark::State& state) {
  CorridorOptions options;
  options.hubs = static_cast<int>(state.range(0));
  options.trucks = static_cast<int>(state.range(1));
  const NetworkGame game(generate_corridor(options));
  NetworkDynamics last;
  for (auto _ : state) {
    last = network_sweep_dynamics(game);
    benchmark::DoNotOptimize(last.moves);
  }
  state.counters["rounds"] = last.rounds;
  state.counters["moves"] = last.moves;
  state.counters["welfare"] = evaluate(game, last.profile).welfare;
}
BENCHMARK(BM_NetworkAlgorithmOneCorridor)
    ->Args({3, 1000})
    ->Args({10, 100})
    ->Args({10, 1000})
    ->Args({10, 3000})
    ->Unit(benchmark::kMillisecond);

}  // namespace
