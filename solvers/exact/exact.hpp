#pragma once
/// Exact maximisation of the welfare W (the social optimum) and of the potential Phi: the
/// `optimum` and `potential-max` solvers and their default engine, a bounded dynamic program.

#include <cstdint>
#include <vector>

#include "model/subgames.hpp"
#include "solvers/maximiser.hpp"
#include "solvers/registry.hpp"

namespace platoon {

/// Sub-games whose unbounded program has more transitions than this are also bounded by
/// the Lagrangian slot relaxation (lagrangian.hpp); below it the plain bounds are cheaper.
inline constexpr double kPricingFrom = 1 << 16;
/// The transitions the exact pass may try from the beam's incumbent before the
/// neighbourhood search is called in. Measured: 1 million keeps the chains the beam
/// solves at their speed (the ±500 s hub day's max Phi 0.5-1.8 s a day) and costs N = 50's
/// hardest W* about 1 s (3 million: 3.7 s; neighbourhoods first: 0.3 s, but every chain
/// the beam proves at once 3-7 times slower).
inline constexpr std::int64_t kQuickPassNodes = 1000000;

/// The dynamic program's settings (its engine's options).
struct DpSettings {
  /// See kPricingFrom; tests set 0 to check the priced bounds on games brute force can solve.
  double pricing_from = kPricingFrom;
  /// Sub-games of at least this many vehicles get lanes reused as windows close (above 64
  /// always); tests set 0 to check the reuse on games brute force can solve.
  int frontier_from = 65;
  /// False stops each sub-game's program after the neighbourhood search that starts its
  /// incumbent (not proven): tests check that search's profile alone.
  bool exact_pass = true;
  /// See kQuickPassNodes; tests set 1 so that the neighbourhood search always follows.
  std::int64_t quick_pass_nodes = kQuickPassNodes;
  /// The program's masks hold at least this many lanes (64, 128 or 256; the narrowest the
  /// frontier fits by default); tests set 256 to check the wide masks on small games.
  int lanes_at_least = 0;
  /// Sub-games whose frontier is wider are refused (size-cap): `enumerate`, whose own
  /// searches stop at kMaxFrontier, asks no more of the program than that.
  int lanes_at_most = kMaxProgramFrontier;
  /// Arithmetic `exact`: the program's comparisons of W or Phi that the doubles cannot
  /// settle (within 1e-9) are decided in rationals of the file's decimals, so the profile
  /// is a maximiser exactly (for Phi an NE with no gain at all, as Gambit decides).
  bool exact_arithmetic = false;
  /// Each vehicle's window narrowed to the slots where some maximiser may put it
  /// (admissible_windows); tests set false to check that the optimum is the same.
  bool narrow_windows = true;
};

/// The dynamic program: the game is split into independent sub-games, and each is solved
/// by a program over its slots in time order whose state is the set of members still to
/// leave (only members whose windows hold the slot can be waiting: the frontier). Slots
/// decided in order have exact platoon sizes, so the program is exact for any saving table. Every limit is `watch`'s,
/// which the incumbent's dynamics share. `hint`, when given, is a known profile that the program must beat to keep a
/// state (the better of it and the dynamics' outcome is used): a good one prunes far more.
Maximum maximise(const Game& game, ExactObjective objective, StopWatch& watch, const Profile* hint = nullptr,
                 const DpSettings& settings = {});

/// The engine `dp` (the default), with its options `pricing-from` and `frontier-from`.
MaximiserEngine dynamic_program_engine();

/// `optimum`: a profile maximising W, with a matching upper bound, by any of `engines`
/// (the first is the default of its `engine` option).
SolverEntry optimum_solver(const std::vector<MaximiserEngine>& engines);
/// `potential-max`: a profile maximising Phi (always an NE), with a matching upper bound.
SolverEntry potential_max_solver(const std::vector<MaximiserEngine>& engines);

}  // namespace platoon
