// Benchmarks of the fleet game (solvers/fleet/): one exact joint best response of a fleet
// of 20 trucks inside a 100-truck day, and fleet NE sets over the paper's study with
// k fleets per instance.
#include <benchmark/benchmark.h>

#include "model/game_state.hpp"
#include "model/generator.hpp"
#include "solvers/best_response/best_response.hpp"
#include "solvers/fleet/fleet.hpp"
#include "solvers/fleet/fleet_response.hpp"

namespace {

using namespace platoon;

/// The paper's set-up (alpha 1500) with 100 trucks; every fifth truck in file order belongs
/// to fleet "A" (20 trucks), the others each to a fleet of their own.
Game hundred_trucks(std::uint64_t seed) {
  GeneratorOptions o;
  o.vehicles = 100;
  o.alpha = 1500;
  o.seed = seed;
  Instance inst = generate_instance(o);
  for (std::size_t i = 0; i < inst.vehicles.size(); i += 5) inst.vehicles[i].fleet = "A";
  return Game(std::move(inst));
}

/// Fleet A's exact best response against the others at the vehicle-level outcome of
/// Algorithm 1 (args: seed, and 1 to start from s = t instead).
void BM_FleetResponse20of100(benchmark::State& state) {
  const Game game = hundred_trucks(static_cast<std::uint64_t>(state.range(0)));
  StopWatch unlimited(Limits{0, 0, 0}, nullptr);
  const Profile start =
      state.range(1) == 1 ? game.preferred_profile() : sweep_dynamics(game, Objective::utility, unlimited).profile;
  const GameState at(game, start);
  FleetResponder responder(game, Players::by_fleet(game));
  double gain = 0;
  for (auto _ : state) {
    StopWatch watch(Limits{0, 0, 0}, nullptr);
    const auto r = responder.respond(at, 0, watch);
    gain = r->value - r->current;
    benchmark::DoNotOptimize(gain);
  }
  state.counters["gain"] = gain;
}
BENCHMARK(BM_FleetResponse20of100)->ArgsProduct({{1, 2, 3}, {0, 1}})->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace
