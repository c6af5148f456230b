#include "solvers/best_response/best_response.hpp"

#include "model/evaluation.hpp"
#include "model/exact_payoffs.hpp"
#include "model/game_state.hpp"

#include <algorithm>
#include <limits>
#include <memory>
#include <optional>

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
    for (std::size_t k = static_cast<std::size_t>(slot) + static_cast<std::size_t>(size_); k >= 1; k /= 2)
      tree_[k] = stamp;
  }
  /// Latest stamp in [lo, hi].
  std::int64_t latest(int lo, int hi) const {
    std::int64_t out = -1;
    for (std::size_t l = static_cast<std::size_t>(lo) + static_cast<std::size_t>(size_),
                     r = static_cast<std::size_t>(hi) + static_cast<std::size_t>(size_) + 1;
         l < r; l /= 2, r /= 2) {
      if (l & 1) out = std::max(out, tree_[l++]);
      if (r & 1) out = std::max(out, tree_[--r]);
    }
    return out;
  }

 private:
  int size_ = 1;
  std::vector<std::int64_t> tree_;
};

struct SweepSettings {
  bool incremental = true;
  bool trace = false;
  /// Arithmetic `exact`: moves and ties decided in rationals of the file's decimals.
  const ExactPayoffs* exact = nullptr;
};

/// How far apart two of the doubles' values must be for their order to be certain: far
/// above their rounding (1e-13 on values of hundreds of dollars), and SPEC's tolerance.
constexpr double kExactFilter = 1e-9;

/// The best response in exact arithmetic: i moves only when some slot is worth more,
/// exactly, than its own, and then takes the earliest slot of exactly the largest value
/// (SPEC's rule with tolerance 0). The doubles decide where they are unambiguous (one slot
/// stands out by more than kExactFilter); rationals decide the rest (a fallback).
int exact_best_response(const Game& game, const GameState& state, const ExactPayoffs& exact, int i, Objective objective,
                        ExactDecisions& decisions) {
  const int current = state.slot_of(i);
  const int lo = game.first_slot(i), hi = game.last_slot(i);
  ++decisions.decisions;
  std::vector<double> values;
  double best = -std::numeric_limits<double>::infinity();
  for (int t = lo; t <= hi; ++t) {
    values.push_back(state.value(i, t, objective));
    best = std::max(best, values.back());
  }
  const double now = values[static_cast<std::size_t>(current - lo)];
  std::vector<int> near;  // the slots that may be exact maxima
  for (int t = lo; t <= hi; ++t) {
    if (values[static_cast<std::size_t>(t - lo)] >= best - kExactFilter) near.push_back(t);
  }
  if (best - now > kExactFilter && near.size() == 1) return near.front();
  ++decisions.fallbacks;
  const Rational stay = exact_value(game, exact, state.profile(), i, current, objective);
  Rational top = stay;
  std::vector<Rational> near_values;
  for (int t : near) {
    near_values.push_back(t == current ? stay : exact_value(game, exact, state.profile(), i, t, objective));
    top = std::max(top, near_values.back());
  }
  if (top == stay) return current;
  for (std::size_t k = 0; k < near.size(); ++k) {
    if (near_values[k] == top) return near[k];
  }
  return current;  // not reached: top is one of near_values
}

/// What arithmetic `exact` adds to a sweep solver's answer.
class ExactSweepReport : public SolverReport {
 public:
  explicit ExactSweepReport(ExactDecisions decisions) : decisions_(decisions) {}
  void write_json(const Game&, nlohmann::ordered_json& solution) const override {
    solution["exact_arithmetic"] = {{"decisions", decisions_.decisions}, {"fallbacks", decisions_.fallbacks}};
  }
  std::vector<std::string> csv_cells(const Game&) const override { return {}; }
  void write_text(const Game&, std::ostream& out) const override {
    out << "exact arithmetic  " << decisions_.decisions << " best responses, " << decisions_.fallbacks
        << " decided in rationals (near-ties of the doubles)\n";
  }

 private:
  ExactDecisions decisions_;
};

/// The best response of vehicle i now, or its current slot; `answered` and `changes`
/// let the incremental path skip a vehicle whose window is unchanged since it last answered.
int next_slot(const Game& game, GameState& state, int i, Objective objective, const SweepSettings& settings,
              const SlotChanges& changes, std::vector<std::int64_t>& answered, std::int64_t clock,
              ExactDecisions& decisions) {
  if (!settings.incremental && settings.exact == nullptr) {
    return plain_best_response(game, state.profile(), i, objective).slot;
  }
  std::int64_t& last = answered[static_cast<std::size_t>(i)];
  if (settings.incremental && changes.latest(game.first_slot(i), game.last_slot(i)) < last) return state.slot_of(i);
  const int to = settings.exact != nullptr ? exact_best_response(game, state, *settings.exact, i, objective, decisions)
                                           : state.best_response(i, objective).slot;
  last = clock + (to != state.slot_of(i) ? 1 : 0) + 1;
  return to;
}

/// Sweeps until one changes nothing or `watch` says stop. Each sweep is one node.
Result run_sweeps(const Game& game, const SweepSettings& settings, const Hooks& hooks, Objective objective,
                  Status converged, StopWatch& watch, const Profile& start) {
  GameState state(game, start);
  Result result;
  const bool record = settings.trace || hooks.on_move;
  double potential = record ? evaluate(game, state.profile()).potential : 0.0;
  // Stamps grow with every move, so a newer mark always overwrites an older maximum.
  SlotChanges changes(game.slot_count());
  std::vector<std::int64_t> answered(static_cast<std::size_t>(game.vehicle_count()), -1);
  std::int64_t clock = 0;
  ExactDecisions decisions;
  bool changed = true;
  bool stopped = false;
  while (changed && !stopped) {
    if (watch.should_stop() || watch.count_node()) break;
    ++result.stats.rounds;
    changed = false;
    for (int i = 0; i < game.vehicle_count(); ++i) {
      // Sweeps over many vehicles take long: limits are looked at inside them too.
      if ((i & 1023) == 1023 && watch.should_stop()) {
        stopped = true;
        break;
      }
      const int from = state.slot_of(i);
      const int to = next_slot(game, state, i, objective, settings, changes, answered, clock, decisions);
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
        if (settings.trace) result.trace.push_back(move);
        if (hooks.on_move) hooks.on_move(move);
      }
    }
  }
  if (changed || stopped) {
    mark_stopped(result, watch);
  } else {
    result.status = converged;
  }
  result.profile = state.profile();
  result.stats.seconds = watch.seconds();
  if (settings.exact != nullptr) result.report = std::make_shared<ExactSweepReport>(decisions);
  return result;
}

SolverEntry sweep_solver(std::string name, std::string description, Objective objective, Status converged) {
  SolverEntry entry;
  entry.name = std::move(name);
  entry.description = std::move(description);
  entry.profile_is_equilibrium = objective == Objective::utility;
  entry.options = {{"incremental",
                    "false: the from-scratch reference best response (for checking; slower)",
                    OptionSpec::Type::boolean,
                    true,
                    0,
                    0,
                    {}},
                   {"arithmetic",
                    "tolerance: the tolerance rule of docs/formats.md §2 (a move must gain more than 1e-9); exact: a "
                    "move must gain anything, "
                    "ties to the earliest slot of exactly the best value, decided in rationals of the file's "
                    "decimals where the doubles are within 1e-9",
                    OptionSpec::Type::choice,
                    std::string("tolerance"),
                    0,
                    0,
                    {"tolerance", "exact"}}};
  entry.entry = [objective, converged](const Game& game, const Options& options, const Hooks& hooks) {
    StopWatch watch(options.limits, hooks.cancel);
    SweepSettings settings{options.values.get_bool("incremental"), options.trace};
    // Tabulated only when asked for: it refuses saving and deviation models without an
    // exact form (InvalidInput).
    std::optional<ExactPayoffs> exact;
    if (options.values.get_string("arithmetic") == "exact") settings.exact = &exact.emplace(game);
    Result r = run_sweeps(game, settings, hooks, objective, converged, watch, game.preferred_profile());
    r.stats.nodes = watch.nodes();
    return r;
  };
  return entry;
}

}  // namespace

SolverEntry best_response_solver() {
  return sweep_solver("best-response", "best-response dynamics, the paper's Algorithm 1 (an NE)", Objective::utility,
                      Status::equilibrium);
}

SolverEntry cooperative_local_solver() {
  return sweep_solver("cooperative-local", "the paper's cooperative solution: sweeps maximising W", Objective::welfare,
                      Status::local_optimum);
}

Result sweep_dynamics(const Game& game, Objective objective, StopWatch& watch, const Profile* start) {
  return run_sweeps(game, SweepSettings{}, Hooks{}, objective,
                    objective == Objective::utility ? Status::equilibrium : Status::local_optimum, watch,
                    start != nullptr ? *start : game.preferred_profile());
}

}  // namespace platoon
