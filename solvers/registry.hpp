#pragma once
/// Solver plug-ins by name, for the CLI, the study, the benchmarks, the fuzz target and the
/// tests alike. A plug-in is everything the rest of the program knows about a solver.

#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "solvers/solver.hpp"

namespace platoon {

using SolveFunction = std::function<Result(const Game&, const Options&, const Hooks&)>;

/// What a solver's `bound` bounds, and what status `optimal` proves maximal.
enum class Maximises { nothing, welfare, potential };

/// A solver's whole plug-in: its name, what it does, its own option table, the entry point
/// and the CSV columns its report fills (SolverReport::csv_cells).
struct SolverEntry {
  std::string name;         ///< as on the command line
  std::string description;  ///< one line for `platoon solvers`
  bool exact = false;       ///< proves its answer (its nodes are search nodes; may report a bound)
  Maximises maximises = Maximises::nothing;
  bool profile_is_equilibrium = false;  ///< when it finishes, its profile is a pure NE
  /// Its players are the instance's fleets (Players::by_fleet): the NE it claims are
  /// fleet-level ones (no fleet gains by any joint change), not the vehicles'.
  bool fleet_players = false;
  std::vector<OptionSpec> options;
  std::vector<std::string> csv_columns;
  SolveFunction entry;

  /// The option called `name`, or nullptr.
  const OptionSpec* option(std::string_view name) const;
  /// The option called `name`; InvalidInput at `name` listing the solver's options otherwise.
  const OptionSpec& require_option(const std::string& name) const;
  /// `given` checked against the table (unknown names, wrong types, values out of range
  /// are InvalidInput naming the option) with every default filled in.
  OptionValues resolve(const OptionValues& given) const;
  /// Reads "key=value" text as the option's type; InvalidInput naming the key otherwise.
  OptionValue parse_value(const std::string& key, const std::string& text) const;
  /// Solves with `options.values` resolved first.
  Result solve(const Game& game, const Options& options, const Hooks& hooks = {}) const;
};

/// Every registered solver, in registration order.
const std::vector<SolverEntry>& registered_solvers();
/// The solver called `name`, or nullptr.
const SolverEntry* find_solver(std::string_view name);
/// The solver called `name`; InvalidInput at `path` listing the known names otherwise.
const SolverEntry& require_solver(std::string_view name, const std::string& path);
/// "a, b, c" for messages.
std::string solver_names();

/// The option table as readable lines (name, type, default, range, description).
std::string describe_options(const SolverEntry& solver);
/// The same table in Markdown (the manual's generated solver reference).
std::string options_markdown(const SolverEntry& solver);

}  // namespace platoon
