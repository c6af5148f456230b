#pragma once
/// What both engines of `logit` make of a mixed profile at a lambda: the branch's points,
/// the most likely profile, and the bookkeeping of which vehicle settled when.

#include <string>
#include <vector>

#include "solvers/logit/logit.hpp"

namespace platoon {

/// The point (E[W], E[Phi], regret, fixed-point residual) of the mix p with utilities u.
QrePoint qre_point(const MixedGame& mixed, const std::vector<double>& p, const std::vector<double>& u, double lambda,
                   bool requested);

/// Each player's most likely slot, in a profile of the whole game whose other vehicles
/// keep their preferred slots; exact ties go to the earliest.
Profile most_likely(const MixedGame& mixed, const std::vector<double>& p);

/// The largest utility any vehicle can make minus the smallest: what regrets are relative to.
double payoff_range(const Game& game);

/// Newton on the logit equations at fixed lambda from the mix p (UMFPACK, as the path's
/// requested lambdas): p becomes the logit equilibrium there; false when Newton fails.
bool polish_qre(const MixedGame& mixed, double lambda, std::vector<double>& p, const StopWatch& watch);

/// Appends points to a branch, tracking when each player's most likely slot last changed,
/// and closes it: the end's most likely profile, whether the players' part of it is a pure
/// NE, the settling lambdas (per player).
class BranchRecorder {
 public:
  /// Thins the points' probabilities past settings.listed_probabilities (QreSettings).
  BranchRecorder(const MixedGame& mixed, QreBranch& branch, const QreSettings& settings);
  void record(QrePoint point);
  const QreBranch& finish(StopReason stop, const std::string& message);

  /// What record() keeps besides the points: enough to take the branch back to an earlier
  /// point (the path follower's retreat from a loop).
  struct Mark {
    std::size_t points = 0;
    Profile last;
    std::vector<double> changed_at;
  };
  Mark mark() const { return {branch_.points.size(), last_, changed_at_}; }
  /// Drops the points recorded after `mark` and its settling bookkeeping; `p`, the
  /// probabilities of the point at the mark, puts them back if they had been thinned.
  void rewind(const Mark& mark, const std::vector<double>& p);

 private:
  const MixedGame& mixed_;
  QreBranch& branch_;
  Profile last_;
  std::vector<double> changed_at_;
  std::size_t thinned_to_ = 1;  ///< points before this index are thinned (the first never is)
};

}  // namespace platoon
