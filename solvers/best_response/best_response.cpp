#include "solvers/best_response/best_response.hpp"

#include "model/evaluation.hpp"
#include "model/game_state.hpp"

#include <algorithm>

namespace platoon {
namespace {

/// Latest change per slot, with range maxima: tells whether anything moved inside a
/// vehicle's window since its last best response. A vehicle whose window is unchanged
/// would answer the same again (a best response is stable against an unchanged rest), so
/// skipping it leaves the sweep's outcome exactly as Algorithm 1 defines it.
class SlotChanges {
 public:
  explicit SlotChanges(int slots) {
    while (size_ < slots) size_ *= 2;
    tree_.assign(2 * static_cast<std::size_t>(size_), -1);
  }
  void mark(int slot, std::int64_t stamp) {
    for (std::size_t k = static_cast<std::size_t>(slot) + static_cast<std::size_t>(size_); k >= 1; k /= 2) tree_[k] = stamp;
  }
  /// Latest stamp in [lo, hi].
  std::int64_t latest(int lo, int hi) const {
    std::int64_t out = -1;
    for (std::size_t l = static_cast<std::size_t>(lo) + static_cast<std::size_t>(size_),
                     r = static_cast<std::size_t>(hi) + static_cast<std::size_t>(size_) + 1;
         l < r;
         l /= 2, r /= 2) {
      if (l & 1) out = std::max(out, tree_[l++]);
      if (r & 1) out = std::max(out, tree_[--r]);
    }
    return out;
  }

 private:
  int size_ = 1;
  std::vector<std::int64_t> tree_;
};

Result run_sweeps(const Game& game, const Options& options, const Hooks& hooks, Objective objective,
                  Status converged) {
  StopWatch watch(options.limits, hooks.cancel);
  GameState state(game, game.preferred_profile());
  Result result;
  const bool record = options.trace || hooks.on_move;
  double potential = record ? evaluate(game, state.profile()).potential : 0.0;
  // Stamps grow with every move, so a newer mark always overwrites an older maximum.
  SlotChanges changes(game.slot_count());
  std::vector<std::int64_t> answered(static_cast<std::size_t>(game.vehicle_count()), -1);
  std::int64_t clock = 0;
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
        if (changes.latest(game.first_slot(i), game.last_slot(i)) < answered[static_cast<std::size_t>(i)]) continue;
        to = state.best_response(i, objective).slot;
        answered[static_cast<std::size_t>(i)] = clock + (to != state.slot_of(i) ? 1 : 0) + 1;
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
      ++clock;
      changes.mark(from, clock);
      changes.mark(to, clock);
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
