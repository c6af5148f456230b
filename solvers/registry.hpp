#pragma once
/// Solver names mapped to entry points, for the CLI, the study, benchmarks and tests.

#include <string>
#include <string_view>
#include <vector>

#include "solvers/solver.hpp"

namespace platoon {

using SolveFunction = Result (*)(const Game&, const Options&, const Hooks&);

struct SolverEntry {
  std::string name;         ///< as on the command line
  std::string description;  ///< one line for --help
  SolveFunction solve;
  bool exact;               ///< proves its answer (honours node limits, may report a bound)
};

/// Every registered solver, in registration order.
const std::vector<SolverEntry>& registered_solvers();
/// The solver called `name`, or nullptr.
const SolverEntry* find_solver(std::string_view name);
/// "a, b, c" for messages.
std::string solver_names();

}  // namespace platoon
