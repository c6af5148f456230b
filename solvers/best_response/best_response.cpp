#include "solvers/best_response/best_response.hpp"

#include "model/evaluation.hpp"
#include "model/game_state.hpp"

namespace platoon {
namespace {

Result run_sweeps(const Game& game, const Options& options, const Hooks& hooks, Objective objective,
                  Status converged) {
  StopWatch watch(options.limits, hooks.cancel);
  GameState state(game, game.preferred_profile());
  Result result;
  const bool record = options.trace || hooks.on_move;
  double potential = record ? evaluate(game, state.profile()).potential : 0.0;
  bool changed = true;
  while (changed) {
    if (std::string why = watch.stop_reason(); !why.empty()) {
      result.message = why;
      break;
    }
    if (options.limits.nodes > 0 && result.stats.rounds >= options.limits.nodes) {
      result.message = "sweep limit reached";
      break;
    }
    ++result.stats.rounds;
    changed = false;
    for (int i = 0; i < game.vehicle_count(); ++i) {
      int to;
      if (options.incremental) {
        to = state.best_response(i, objective).slot;
      } else {
        to = plain_best_response(game, state.profile(), i, objective).slot;
      }
      const int from = state.slot_of(i);
      if (to == from) continue;
      if (record) {
        // The potential moves exactly as the mover's utility does (Theorem 1).
        potential += state.value(i, to, Objective::utility) - state.value(i, from, Objective::utility);
      }
      state.move(i, to);
      ++result.stats.moves;
      changed = true;
      if (record) {
        const Move move{static_cast<int>(result.stats.rounds), i, from, to, potential};
        if (options.trace) result.trace.push_back(move);
        if (hooks.on_move) hooks.on_move(move);
      }
    }
  }
  result.status = changed ? Status::limit_reached : converged;
  result.profile = state.profile();
  result.stats.seconds = watch.seconds();
  return result;
}

}  // namespace

Result solve_best_response(const Game& game, const Options& options, const Hooks& hooks) {
  return run_sweeps(game, options, hooks, Objective::utility, Status::equilibrium);
}

Result solve_cooperative_local(const Game& game, const Options& options, const Hooks& hooks) {
  return run_sweeps(game, options, hooks, Objective::welfare, Status::local_optimum);
}

}  // namespace platoon
