// libFuzzer target for every loader and for the evaluation of whatever loads.
// The first byte picks the loader: 0 instance (then evaluation, dynamics, exact search
// under small limits, every registered solver, the logit chain of small games), 1 study
// config, 2 solution file against a fixed small game, 3 worst-case search config (then
// one evaluation of each objective at the box's centre for small N), 4 network game file
// (then Algorithm 1 under a round limit, and the brute force where it is small).
#include <cstddef>
#include <cstdint>
#include <string>

#include "model/errors.hpp"
#include "model/evaluation.hpp"
#include "model/game_state.hpp"
#include "model/instance.hpp"
#include "model/network_instance.hpp"
#include "solvers/network/network_dynamics.hpp"
#include "solvers/registry.hpp"
#include "solvers/solution_json.hpp"
#include "study/study.hpp"
#include "study/worst_case.hpp"
#if PLATOON_HAS_MARKOV
#include "solvers/markov/dynamics_report.hpp"
#endif

namespace {

using namespace platoon;

const Game& fixed_game() {
  static const Game game(parse_instance(R"({"format":"platoon-instance/1",
    "network":{"origin":"v1","edges":[{"from":"v1","to":"v2","length":1000},{"from":"v2","to":"v3","length":500}]},
    "saving":{"model":"follower","kp":0.01},"deviation":{"model":"linear","kt":0.1},
    "vehicles":[{"id":"A","destination":"v2","preferred":0,"window":[0,100]},
                {"id":"B","destination":"v3","preferred":10,"window":[0,100]}]})",
                                        "fixed"));
  return game;
}

void exercise_instance(const std::string& text) {
  const Game game(parse_instance(text, "fuzz"));
  if (game.vehicle_count() > 200 || game.network().edge_count() > 2000) return;
  const Profile s = game.preferred_profile();
  (void)evaluate(game, s);
  (void)improvements(game, s);
  Options options;
  options.limits.nodes = 200;
  options.limits.time_seconds = 0.5;
  // Every registered solver, with its default options: a new one is fuzzed by registering it.
  for (const SolverEntry& solver : registered_solvers()) {
    const Result r = solver.solve(game, options, Hooks{});
    (void)solution_to_json(game, solver.name, r, true).dump();
    if (r.report) (void)r.report->csv_cells(game);
  }
#if PLATOON_HAS_MARKOV
  // The logit chain of small games, at a mild and a harsh noise (the accuracy guards).
  if (profile_count(game, 400)) {
    StopWatch watch(options.limits, nullptr);
    const LogitDynamics d = logit_dynamics(game, s, {0.5, 40.0}, LogitSettings{}, watch);
    nlohmann::ordered_json out;
    write_logit_dynamics(game, d, out);
    (void)out.dump();
  }
#endif
}

void exercise_search_config(const std::string& text) {
  const SearchConfig config = parse_search_config(text);
  for (int n : config.vehicles) {
    if (n > 8) continue;
    const InstanceBox box(config, n);
    const Game game(box.instance(std::vector<double>(static_cast<std::size_t>(box.dimension()), 0.5)));
    for (LossMeasure m : config.objectives) (void)measure_loss(game, m, Limits{0.05, 1000});
  }
}

void exercise_network(const std::string& text) {
  const NetworkGame game(parse_network_instance(text, "fuzz"));
  if (game.truck_count() > 30 || game.instance().network.edge_count() > 200) return;
  for (int i = 0; i < game.truck_count(); ++i)
    if (game.plan_count(i) > 1e4) return;  // the dynamics' programs stay small
  const NetworkDynamics dynamics = network_sweep_dynamics(game, 20);
  (void)evaluate(game, dynamics.profile);
  (void)network_equilibria_by_brute_force(game, 2000);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::string text(reinterpret_cast<const char*>(data) + 1, size - 1);
  try {
    switch (data[0] % 5) {
      case 0:
        exercise_instance(text);
        break;
      case 1:
        (void)parse_study_config(text);
        break;
      case 2:
        (void)evaluate(fixed_game(), parse_solution_profile(fixed_game(), text));
        break;
      case 3:
        exercise_search_config(text);
        break;
      case 4:
        exercise_network(text);
        break;
    }
  } catch (const InvalidInput&) {
    // Rejected input is the expected outcome for most of the corpus.
  }
  return 0;
}
