#pragma once
/// The one entry shape every solver shares: Result solve(const Game&, const Options&, Hooks),
/// with the stop watch that enforces the limits, the option values of a solver's own
/// option table, and the typed extra payload a solver may attach to its result.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <ostream>
#include <string>
#include <variant>
#include <vector>

#include "model/game.hpp"

namespace platoon {

/// What happened to the problem (SPEC §4 `status`); `cycle`: dynamics that revisited a
/// profile and would go round for ever (the fleet game is not a potential game).
enum class Status { equilibrium, local_optimum, optimal, limit_reached, cycle };
std::string to_string(Status status);

/// Why a solver stopped before finishing; `none` when it finished. `lambda_limit`: a
/// logit branch reached its largest lambda before its end; `path_lost`: a path follower
/// could not continue (a singular system, or steps shrunk below the smallest allowed).
enum class StopReason { none, time_limit, node_limit, memory_limit, cancelled, size_cap, lambda_limit, path_lost };
/// "time-limit", "node-limit", "memory-limit", "cancelled", "size-cap", "lambda-limit",
/// "path-lost" ("" for none).
std::string to_string(StopReason reason);

/// Stopping rules shared by every solver. Zero means no limit.
struct Limits {
  double time_seconds = 0;                          ///< wall-clock seconds, >= 0
  std::int64_t nodes = 0;                           ///< search nodes (exact solvers) or sweeps (dynamics)
  std::size_t memory_bytes = std::size_t{4} << 30;  ///< the process's resident size, bytes
};

/// What is wrong with a limit as a user gives it ("" when nothing): `time-limit` in
/// seconds in [0, 1e9], `node-limit` a whole count in [0, 2^62], `memory-limit` in MiB in
/// [1, 1e7]. The command's flags and the Python module's arguments both ask this, so they
/// refuse the same values with the same words.
std::string limit_problem(const std::string& name, const std::string& text);
/// The three limits as given (memory in MiB), checked by limit_problem: InvalidInput at
/// `time-limit`, `node-limit` or `memory-limit` otherwise.
Limits checked_limits(double time_seconds, double nodes, double memory_mib);

/// The process's resident set size now, in bytes (0 where /proc is unreadable).
std::size_t resident_bytes();

/// The one place solvers ask "should I stop?": wall clock, cancel flag, node count and the
/// process's resident memory. One watch serves a whole solve, inner runs included (the
/// incumbent's dynamics, local searches), so the limits hold for all of it together.
class StopWatch {
 public:
  StopWatch(const Limits& limits, const std::atomic<bool>* cancel);

  double seconds() const { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count(); }
  const Limits& limits() const { return limits_; }
  std::int64_t nodes() const { return nodes_; }

  /// Counts one search node; true (and the node is not counted) when a limit says stop:
  /// at most limits().nodes are counted. Cheap: the clock, the cancel flag and the memory
  /// are looked at only every few calls.
  bool count_node() {
    if (limits_.nodes > 0 && nodes_ >= limits_.nodes) return stop(StopReason::node_limit);
    ++nodes_;
    return (nodes_ & 63) == 0 && should_stop();
  }
  /// Counts nodes an outside engine searched (CBC's), for the report and the node limit.
  void add_nodes(std::int64_t nodes) { nodes_ += nodes; }
  /// True when the time is up, the cancel flag is set or memory is above the limit. The
  /// resident size is read at most every few milliseconds.
  bool should_stop();
  /// True when allocating `bytes` more would take the process above its memory limit
  /// (then reason() is memory_limit): asked before large allocations such as a rehash.
  bool would_exceed_memory(std::size_t bytes);
  /// The bytes the process may still allocate under its memory limit (the largest size_t
  /// when there is none), read afresh: for lists that must stop growing before they pass it.
  std::size_t memory_headroom() const;
  /// True when `more` seconds would take the solve past its time limit (then reason() is
  /// time_limit): asked by engines that take that long to stop once told to.
  bool would_exceed_time(double more) {
    if (limits_.time_seconds > 0 && seconds() + more >= limits_.time_seconds) return stop(StopReason::time_limit);
    return false;
  }
  /// Why the first stop was called for, `none` if it was not (a later check, e.g. of the
  /// memory a stopped search would still ask for, does not hide the limit that stopped it).
  StopReason reason() const { return reason_; }
  /// A readable reason, e.g. "time limit reached"; empty for none.
  std::string message() const;

 private:
  bool stop(StopReason why) {
    if (reason_ == StopReason::none) reason_ = why;
    return true;
  }
  bool memory_above(std::size_t extra);

  std::chrono::steady_clock::time_point start_;
  Limits limits_;
  const std::atomic<bool>* cancel_;
  std::int64_t nodes_ = 0;
  StopReason reason_ = StopReason::none;
  std::chrono::steady_clock::time_point memory_checked_;
};

/// One value of a solver option.
using OptionValue = std::variant<bool, std::int64_t, double, std::string>;

/// One entry of a solver's option table, as HiGHS registers its options.
struct OptionSpec {
  enum class Type { boolean, integer, real, choice, text };
  std::string name;         ///< as on the command line (`--name` or `--option name=value`)
  std::string description;  ///< one line
  Type type = Type::boolean;
  OptionValue default_value;
  double min = 0, max = 0;           ///< integer and real: the inclusive range
  std::vector<std::string> choices;  ///< choice: the accepted values
};

/// "true", "42", "0.5", "dp": a value as a user writes it.
std::string to_string(const OptionValue& value);

/// A solver's option values by name. Solvers read them through the typed getters; the
/// registry fills in every default and checks names, types and ranges before a solve.
class OptionValues {
 public:
  void set(const std::string& name, OptionValue value) { values_[name] = std::move(value); }
  bool has(const std::string& name) const { return values_.count(name) != 0; }
  bool get_bool(const std::string& name) const { return std::get<bool>(at(name)); }
  std::int64_t get_integer(const std::string& name) const { return std::get<std::int64_t>(at(name)); }
  double get_real(const std::string& name) const { return std::get<double>(at(name)); }
  const std::string& get_string(const std::string& name) const { return std::get<std::string>(at(name)); }
  const std::map<std::string, OptionValue>& all() const { return values_; }

 private:
  const OptionValue& at(const std::string& name) const;
  std::map<std::string, OptionValue> values_;
};

/// What every solve is given: the shared limits, whether to record the dynamics' moves,
/// and the values of the solver's own options (its registry entry's table).
struct Options {
  Limits limits;
  bool trace = false;  ///< dynamics: record every move
  OptionValues values;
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

/// A solver's own results beyond the shared ones, with the one hook that reports them:
/// its members of the solution JSON and its cells of the study's CSV, under the columns
/// its registry entry declares.
class SolverReport {
 public:
  virtual ~SolverReport() = default;
  /// Adds the solver's members to a `platoon-solution/1` object.
  virtual void write_json(const Game& game, nlohmann::ordered_json& solution) const = 0;
  /// One cell per column the registry entry declares (SolverEntry::csv_columns), in order.
  virtual std::vector<std::string> csv_cells(const Game& game) const = 0;
  /// Its figures for people (`solve --format text`): one line each, units given.
  virtual void write_text(const Game& game, std::ostream& out) const = 0;
  /// Every profile the report claims is a pure NE (for the conformance tests).
  virtual std::vector<Profile> claimed_equilibria() const { return {}; }
};

struct Result {
  Status status = Status::limit_reached;
  StopReason stop = StopReason::none;  ///< why a limit stopped it (status limit_reached)
  Profile profile;
  Stats stats;
  std::vector<Move> trace;
  std::optional<double> bound;                 ///< proven upper bound on the objective
  std::shared_ptr<const SolverReport> report;  ///< the solver's own results, if any
  std::string message;                         ///< details of why a limit stopped it

  /// The report as its concrete type, or nullptr when the solver attached another or none.
  template <class T>
  const T* report_as() const {
    return dynamic_cast<const T*>(report.get());
  }
};

/// Marks `result` as stopped by `watch`'s reason (limit_reached, typed reason, message),
/// prefixing `where` to the message when given.
void mark_stopped(Result& result, const StopWatch& watch, const std::string& where = {});

}  // namespace platoon
