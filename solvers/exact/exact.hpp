#pragma once
/// Exact maximisation of the welfare W (the social optimum) and of the potential Phi.

#include "solvers/solver.hpp"

namespace platoon {

/// What the exact maximiser maximises.
enum class ExactObjective { welfare, potential };

/// The exact maximum of W or Phi, its profile and how it was obtained.
struct Maximum {
  Profile profile;
  double value = 0;     ///< the objective at `profile`
  double bound = 0;     ///< proven upper bound (== value when proven)
  bool proven = false;  ///< false when a limit stopped the search (profile is the best known)
  std::int64_t nodes = 0;
  std::string message;
};

/// The engine behind `optimum` and `potential-max` with options.engine "dp": the game is
/// split into independent sub-games, and each is solved by a dynamic program over its slots
/// in time order whose state is the set of members still to leave. Slots decided in order
/// have exact platoon sizes, so the program is exact for any saving table; its memory is
/// checked against limits.memory_bytes as it grows.
/// `hint`, when given, is a known profile that the program must beat to keep a state (the
/// better of it and the dynamics' outcome is used): a good one prunes far more.
/// `pricing_from`: sub-games whose unbounded program has more transitions than this are
/// also bounded by the Lagrangian slot relaxation (lagrangian.hpp); below it the plain
/// bounds are cheaper. Tests set 0 to check the priced bounds on games brute force can solve.
inline constexpr double kPricingFrom = 1 << 16;
Maximum maximise(const Game& game, ExactObjective objective, const Limits& limits, const StopWatch& watch,
                 const Profile* hint = nullptr, double pricing_from = kPricingFrom);

/// `optimum`: a profile maximising W, with a matching upper bound. Engines: "dp", "milp".
Result solve_optimum(const Game& game, const Options& options, const Hooks& hooks = {});
/// `potential-max`: a profile maximising Phi (always an NE), with a matching upper bound.
Result solve_potential_max(const Game& game, const Options& options, const Hooks& hooks = {});

}  // namespace platoon
