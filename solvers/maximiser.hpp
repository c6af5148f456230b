#pragma once
/// What the exact maximisers share, whichever engine runs them: the objective, the answer
/// and the engine interface. A neutral header, so that the dynamic program (exact/) and the
/// MILP engine (milp/) never include each other.

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "solvers/solver.hpp"

namespace platoon {

/// What an exact maximiser maximises.
enum class ExactObjective { welfare, potential };

/// The exact maximum of W or Phi, its profile and how it was obtained.
struct Maximum {
  Profile profile;
  double value = 0;     ///< the objective at `profile`
  double bound = 0;     ///< proven upper bound (== value when proven)
  bool proven = false;  ///< false when a limit stopped the search (profile is the best known)
  StopReason stop = StopReason::none;
  std::string message;
  std::shared_ptr<const SolverReport> report;  ///< what the engine reports beyond the answer, if anything
};

/// One way to maximise W or Phi exactly. `options` are the solver's resolved option
/// values (the engine's own among them); every limit is read from `watch`, which the
/// engine shares with whatever it runs inside.
struct MaximiserEngine {
  std::string name;                 ///< the value of the solvers' `engine` option
  std::string description;          ///< one line
  std::vector<OptionSpec> options;  ///< options only this engine reads
  std::function<Maximum(const Game&, ExactObjective, const OptionValues&, StopWatch&)> maximise;
};

/// An upper bound on the members' share of W or Phi that needs no search: nobody saves
/// more than max f per metre of its path, and deviation costs are never negative.
double trivial_bound(const Game& game, const std::vector<int>& members);

}  // namespace platoon
