#pragma once
/// The one entry shape every solver shares: Result solve(const Game&, const Options&, Hooks).

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "model/game.hpp"

namespace platoon {

/// Why a solver stopped (SPEC §4 `status`).
enum class Status { equilibrium, local_optimum, optimal, limit_reached };
std::string to_string(Status status);

/// Stopping rules shared by every solver. Zero means no limit.
struct Limits {
  double time_seconds = 0;              ///< wall-clock seconds, >= 0
  std::int64_t nodes = 0;               ///< search nodes (exact solvers) or sweeps (dynamics)
  std::size_t memory_bytes = std::size_t{4} << 30;  ///< refuse work estimated above this
};

/// Options of all solvers; each reads the fields that concern it.
struct Options {
  Limits limits;
  bool trace = false;        ///< dynamics: record every move
  bool incremental = true;   ///< dynamics: false uses the from-scratch reference best response
  std::string engine = "dp";   ///< exact solvers: "dp" (dynamic program) or "milp" (CBC)
  std::string write_mps;     ///< exact MILP solvers: also write the model to this MPS file
};

/// One move of the dynamics (SPEC §4 `trace`); `potential` is Phi after the move.
struct Move {
  int round = 0;
  int vehicle = -1;
  int from = -1;
  int to = -1;
  double potential = 0;
};

/// One pure NE found by an enumerating solver.
struct Equilibrium {
  Profile profile;
  double welfare = 0;
  double potential = 0;
};

/// Optional callbacks and a cancel flag (Ctrl-C), checked once per natural iteration.
struct Hooks {
  std::function<void(const Move&)> on_move;
  std::function<void(const Equilibrium&)> on_equilibrium;
  const std::atomic<bool>* cancel = nullptr;
};

struct Stats {
  double seconds = 0;
  std::int64_t rounds = 0;
  std::int64_t moves = 0;
  std::int64_t nodes = 0;
};

/// What an enumerating solver reports besides its profile.
struct EquilibriumSummary {
  std::vector<Equilibrium> equilibria;  ///< listed ones (may be capped, see count)
  double count = 0;                     ///< how many pure NE there are (exact when complete)
  bool listed_all = true;               ///< false when only the count is known for some
  double best_welfare = 0;
  double worst_welfare = 0;
  Profile worst;
  double social_optimum = 0;            ///< W*
  std::optional<double> price_of_anarchy;
  std::optional<double> price_of_stability;
};

struct Result {
  Status status = Status::limit_reached;
  Profile profile;
  Stats stats;
  std::vector<Move> trace;
  std::optional<double> bound;                    ///< proven upper bound on the objective
  std::optional<EquilibriumSummary> equilibria;   ///< enumerate only
  std::string message;                            ///< why a limit stopped it, if one did
};

/// Deadline and cancel checks, the one place solvers ask "should I stop?".
class StopWatch {
 public:
  StopWatch(const Limits& limits, const std::atomic<bool>* cancel)
      : start_(std::chrono::steady_clock::now()), limits_(limits), cancel_(cancel) {}
  double seconds() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }
  bool cancelled() const { return cancel_ != nullptr && cancel_->load(std::memory_order_relaxed); }
  bool out_of_time() const { return limits_.time_seconds > 0 && seconds() >= limits_.time_seconds; }
  /// Why to stop now, or empty to go on.
  std::string stop_reason() const {
    if (cancelled()) return "interrupted";
    if (out_of_time()) return "time limit reached";
    return {};
  }

 private:
  std::chrono::steady_clock::time_point start_;
  Limits limits_;
  const std::atomic<bool>* cancel_;
};

}  // namespace platoon
