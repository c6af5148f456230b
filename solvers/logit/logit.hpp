#pragma once
/// Logit (quantal response) equilibria on the compact game: each vehicle plays slot a with
/// probability proportional to exp(lambda u_i(a, p_-i)). The principal branch from
/// lambda = 0 (everyone uniform) is traced by predictor-corrector continuation and selects
/// a pure NE as lambda grows.

#include <memory>
#include <string>
#include <vector>

#include "model/mixed_profile.hpp"
#include "solvers/registry.hpp"

namespace platoon {

/// One point of the branch.
struct QrePoint {
  double lambda = 0;       ///< 1/$
  std::vector<double> p;   ///< the mixed profile, flat (MixedGame's layout)
  double welfare = 0;      ///< E[W], $
  double potential = 0;    ///< E[Phi], $
  double regret = 0;       ///< max over vehicles of max_a u_i(a) - sum_a p_i(a) u_i(a), $
  double residual = 0;     ///< max |p_i(a) - softmax(lambda u_i)(a)|
  bool requested = false;  ///< a lambda of the `lambdas` option, solved exactly there
};

struct QreSettings {
  std::vector<double> lambdas;  ///< report the branch exactly at these
  double max_lambda = 1e12;
  double end_regret = 1e-8;  ///< of the payoff range
  double first_step = 0.03;  ///< arclength
  double max_step = 1e6;
  double min_step = 1e-10;
  int max_newton = 8;
  /// A branch keeps (and the solution lists) every point's probabilities while it holds at
  /// most this many numbers; beyond, only the first point, the requested ones and the last
  /// keep theirs (a long branch of a large game would otherwise fill the memory).
  double listed_probabilities = 1e6;
  /// path: solve the linear systems by slot blocks (SlotBlockSolver), UMFPACK where they
  /// decline; false: UMFPACK on the whole system always.
  bool slot_blocks = true;
  /// path, test hook: just past its k-th turning point the path is put back where it was
  /// just past turning point k - 3, as a step that lands on an earlier part of the branch
  /// would; 0: never.
  int jump_back_after_fold = 0;
  /// path, test hook: false lets a step that changes the sign of det [J; t] stand in a game
  /// without symmetry too (as in a game with one).
  bool keep_orientation = true;
  // The engine ipopt's grid: first lambda, ratio of consecutive ones, Ipopt's tolerance.
  double grid_first = 0.01;
  double grid_ratio = 1.25;
  double ipopt_tolerance = 1e-9;
};

/// The traced branch.
struct QreBranch {
  std::vector<QrePoint> points;  ///< every accepted step, requested lambdas among them, in path order
  bool ended = false;            ///< the end criterion held (and every requested lambda was passed)
  Profile end_profile;           ///< each player's most likely slot at the last point (a whole-game profile)
  /// end_profile is a pure NE (checked exactly, SPEC's tolerance). When not, the branch
  /// ends at a mixed NE: some vehicles stay indifferent between slots as lambda grows.
  bool end_is_equilibrium = false;
  double payoff_range = 0;      ///< $, what end_regret is relative to
  std::vector<double> settled;  ///< per player: the lambda from which its most likely slot no longer changes
  int steps = 0;
  int turning_points = 0;     ///< where lambda turned back (and forward again)
  int retreats = 0;           ///< path: loops found (three turning points met again in a row), retraced more cautiously
  int retraced_steps = 0;     ///< path: the steps those loops took, dropped from `steps`
  int sign_rejections = 0;    ///< path: steps retried shorter because det [J; t] changed sign
  int branch_points = 0;      ///< path: steps across which that sign changed and stood (a game with symmetry: branch
                              ///< points; or at the smallest step)
  int newton_iterations = 0;  ///< path: the corrector's; ipopt: Ipopt's iterations
  int polished = 0;           ///< ipopt: points whose answer Newton had to polish
  int solver_fallbacks = 0;   ///< path: systems the slot blocks declined, solved by UMFPACK whole
  int band_fallbacks = 0;     ///< path: banded reduced systems the check refused, solved again by LU
  double listed_probabilities = 1e6;  ///< QreSettings::listed_probabilities of the run
  int mix_size = 0;                   ///< probabilities per point (the mix's flat length)
  int jumps = 0;                      ///< ipopt: moves of more than 0.05 in a probability between lambdas 1e-7 apart
  StopReason stop = StopReason::none;
  std::string message;
  /// When the game's independent sub-games were traced one by one: each one's branch (in
  /// its players' layout) and its vehicles. The points above are then the products of
  /// theirs: lambda = 0, each requested lambda's first crossing, the common end.
  std::vector<QreBranch> subgames;
  std::vector<std::vector<int>> subgame_vehicles;
};

/// The path follower on one (sub-)game, resumable: run(0) traces the branch from
/// lambda = 0 to its end; run(L) afterwards carries it on to lambda = L exactly (and to the
/// end criterion there), so that independent sub-games traced one by one can be brought
/// to one common lambda.
class QrePathTracer {
 public:
  QrePathTracer(const MixedGame& mixed, const QreSettings& settings, StopWatch& watch);
  ~QrePathTracer();
  QrePathTracer(const QrePathTracer&) = delete;
  QrePathTracer& operator=(const QrePathTracer&) = delete;
  /// Traces on until the end criterion holds at a lambda of at least `until` and past
  /// every requested lambda (landing on `until` exactly when it is beyond the end), or
  /// until a stop. Returns the branch so far.
  const QreBranch& run(double until);
  const QreBranch& branch() const;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

/// Traces the principal branch in log-probabilities (Turocy's formulation) by arclength
/// continuation, every tangent and Newton system solved by UMFPACK; turning points are
/// followed, not jumped. Ends when the mixed regret is below end_regret times the payoff
/// range (as Gambit's logit does), after the largest requested lambda. Each step counts
/// one node of `watch`.
QreBranch trace_qre_branch(const MixedGame& mixed, const QreSettings& settings, StopWatch& watch);

/// The branch of a game that splits into independent sub-games (`groups`, as
/// independent_subgames gives them): the logit equilibria of a product of games are the
/// products of theirs, so each sub-game's branch is traced alone and all are then carried
/// on to the largest end lambda. The whole game's branch first crosses each lambda where
/// every sub-game's does, and ends where they all have ended. Settings and limits as
/// trace_qre_branch; steps, turning points and iterations are summed.
QreBranch trace_qre_subgames(const MixedGame& whole, const std::vector<std::vector<int>>& groups,
                             const QreSettings& settings, StopWatch& watch);

/// The engine `ipopt`: at lambda = 0, each requested lambda and a geometric grid, the logit
/// equilibrium as a local maximiser of E_p[Phi] + (1/lambda) sum_i H(p_i), by Ipopt,
/// warm-started from the previous lambda's. Where the principal branch turns back, such a
/// maximiser cannot follow it and jumps to another. Ipopt runs one solve at a time per
/// process (a lock): Ipopt 3.11 with MUMPS is not thread-safe. Each Ipopt iteration counts
/// one node of `watch`. Only in builds with PLATOON_WITH_IPOPT.
QreBranch maximise_qre_grid(const MixedGame& mixed, const QreSettings& settings, StopWatch& watch);

/// `logit`: the branch, its points in the solution's payload, `departures` the pure NE it
/// selects (status `equilibrium`): its end's most likely profile when that is a pure NE;
/// when the branch ends at a mixed NE, the NE that best-response sweeps reach from that
/// profile (the report says which). Options `engine`, `lambdas`, `max-lambda`,
/// `end-regret`, `first-step`, `max-step`.
SolverEntry logit_solver();

}  // namespace platoon
