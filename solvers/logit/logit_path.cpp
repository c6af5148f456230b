// The engine `path`: the principal logit branch by arclength continuation in
// log-probabilities, each linear system solved by UMFPACK.
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>

#include "solvers/logit/logit.hpp"
#include "solvers/logit/qre_points.hpp"
#include "solvers/logit/slot_blocks.hpp"
#include "solvers/markov/sparse_lu.hpp"

namespace platoon {
namespace {

/// A flat index (int, as MixedGame hands them out) as a vector subscript.
std::size_t slot_index(int k) { return static_cast<std::size_t>(k); }

// Step control (Allgower and Georg's tests): the corrector's first move at most this share
// of the step, each of its moves at most this share of the one before, and consecutive
// tangents at most acos(kMinCosine) = 8 degrees apart.
constexpr double kMaxFirstMove = 0.25;
constexpr double kMaxContraction = 0.5;
constexpr double kMinCosine = 0.99;
constexpr double kMaxProbabilityMove = 0.05;
const double kMaxTurn = std::acos(kMinCosine);
constexpr double kStepMargin = 0.8;
/// In a game without symmetry a step onto another sheet changes the orientation, which is
/// checked at every step, so there the limits that were set against such steps are wider:
/// turns of up to 4 times acos(kMinCosine), moves of twice kMaxProbabilityMove. On the
/// hub day that halves the steps (13,990 to 7,051) with the same turning points and
/// end; 6 times made 200-truck chains skip pairs of turning points close together.
constexpr double kOrientedTurn = 4;
constexpr double kOrientedMove = 2;
/// Turning points whose state the path keeps to go back to (the loops met on a hub's day
/// span fewer than 100).
constexpr std::size_t kFoldStates = 256;

/// The logit equations H(y, c, lambda) = 0 in the unknowns y (log-probabilities, flat),
/// c (one normaliser per vehicle) and lambda:
///   y_i(a) - lambda u_i(a, p_-i) + c_i = 0   for every (i, a),
///   sum_a exp(y_i(a)) - 1 = 0                for every i,
/// m = n + N equations in m + 1 unknowns. The utilities' slopes in the others' slot
/// probabilities are sparse (same slot, shared edge), and so is the Jacobian.
class LogitSystem {
 public:
  LogitSystem(const MixedGame& mixed, bool slot_blocks)
      : mixed_(mixed),
        n_(mixed.size()),
        players_(mixed.players()),
        m_(n_ + players_),
        owner_(owners(mixed)),
        slot_blocks_(slot_blocks),
        blocks_(mixed, owner_) {}
  int equations() const { return m_; }
  int lambda_index() const { return m_; }

  /// The start of the branch: everyone uniform at lambda = 0.
  std::vector<double> start() const {
    std::vector<double> x(static_cast<std::size_t>(m_ + 1), 0.0);
    for (int k = 0; k < n_; ++k) {
      const double count = mixed_.action_count(owner_[static_cast<std::size_t>(k)]);
      x[static_cast<std::size_t>(k)] = -std::log(count);
      x[slot_index(n_ + owner_[slot_index(k)])] = std::log(count);
    }
    return x;
  }

  /// p, u, the slopes and H at x; returns whether every row is within its tolerance.
  bool evaluate(const std::vector<double>& x) {
    ++evaluations_;
    const double lambda = x[static_cast<std::size_t>(m_)];
    p_.resize(static_cast<std::size_t>(n_));
    for (int k = 0; k < n_; ++k) p_[static_cast<std::size_t>(k)] = std::exp(x[static_cast<std::size_t>(k)]);
    mixed_.expected_utilities(p_, u_, &slopes_);
    h_.assign(static_cast<std::size_t>(m_), 0.0);
    bool within = true;
    for (int k = 0; k < n_; ++k) {
      const auto kk = static_cast<std::size_t>(k);
      const double y = x[kk];
      const double lu = lambda * u_[kk];
      h_[kk] = y - lu + x[slot_index(n_ + owner_[kk])];
      // Rounding of the terms themselves: at large lambda, y and lambda u are large.
      within = within && std::abs(h_[kk]) <= 1e-12 * (1 + std::abs(y) + std::abs(lu));
      h_[slot_index(n_ + owner_[kk])] += p_[kk];
    }
    for (int i = 0; i < players_; ++i) {
      double& row = h_[slot_index(n_ + i)];
      row -= 1;
      within = within && std::abs(row) <= 1e-13;
    }
    return within;
  }

  /// J at the last evaluated point into `a` (rows 0..m-1), with its lambda column when
  /// `lambda_column`.
  void add_jacobian(SparseMatrix& a, double lambda, bool lambda_column) const {
    for_each_jacobian_entry(mixed_, owner_, lambda, p_, slopes_, lambda_column ? &u_ : nullptr,
                            [&](int row, int column, double value) { a.add(row, column, value); });
  }

  /// Solves J z = b at the last evaluated point: square, or bordered with the lambda
  /// column and the row `border`. By slot blocks where they are chosen and succeed
  /// (SlotBlockSolver), otherwise by UMFPACK on the whole system; std::runtime_error when
  /// singular.
  std::vector<double> solve(double lambda, const std::vector<double>* border, const std::vector<double>& b,
                            std::size_t max_bytes) {
    if (slot_blocks_) {
      if (factored_ != evaluations_ || factored_lambda_ != lambda) {
        blocks_factored_ = blocks_.factor(lambda, p_, slopes_);
        factored_ = evaluations_;
        factored_lambda_ = lambda;
      }
      std::vector<double> z;
      if (blocks_factored_ && blocks_.solve(border != nullptr ? &u_ : nullptr, border, b, z, max_bytes)) {
        determinant_sign_ = blocks_.determinant_sign();
        return z;
      }
      ++fallbacks_;
    }
    SparseMatrix a(m_ + (border != nullptr ? 1 : 0));
    add_jacobian(a, lambda, border != nullptr);
    if (border != nullptr) {
      for (int k = 0; k <= m_; ++k) {
        if ((*border)[static_cast<std::size_t>(k)] != 0) a.add(m_, k, (*border)[static_cast<std::size_t>(k)]);
      }
    }
    // The patterns stay put along the path (the border's zeros aside): each analysed once.
    determinant_sign_ = 0;
    return a.solve(b, max_bytes, nullptr, border != nullptr ? &bordered_analysis_ : &square_analysis_,
                   &determinant_sign_);
  }
  /// The sign of det of the last system solved (0: not known).
  int determinant_sign() const { return determinant_sign_; }
  /// Solves by UMFPACK where the slot blocks were chosen and declined.
  int fallbacks() const { return fallbacks_; }
  int band_fallbacks() const { return blocks_.band_declined(); }

  const std::vector<double>& residuals() const { return h_; }
  const std::vector<double>& probabilities() const { return p_; }
  const std::vector<double>& utilities() const { return u_; }

 private:
  static std::vector<int> owners(const MixedGame& mixed) {
    std::vector<int> owner(static_cast<std::size_t>(mixed.size()));
    for (int i = 0; i < mixed.players(); ++i) {
      for (int a = 0; a < mixed.action_count(i); ++a) owner[slot_index(mixed.offset(i) + a)] = i;
    }
    return owner;
  }

  const MixedGame& mixed_;
  int n_, players_, m_;
  std::vector<int> owner_;
  std::vector<double> p_, u_, h_;
  std::vector<double> slopes_;
  bool slot_blocks_;
  SlotBlockSolver blocks_;
  long long evaluations_ = 0, factored_ = -1;
  double factored_lambda_ = 0;
  bool blocks_factored_ = false;
  int fallbacks_ = 0;
  int determinant_sign_ = 0;
  SymbolicCache bordered_analysis_, square_analysis_;
};

double norm2(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x * x;
  return std::sqrt(s);
}

/// What UMFPACK may use: the process's limit (it estimates its peak before allocating).
std::size_t solver_bytes(const StopWatch& watch) {
  return watch.limits().memory_bytes == 0 ? std::numeric_limits<std::size_t>::max() : watch.limits().memory_bytes;
}

/// The augmented system [J; t^T] z = b.
std::vector<double> solve_augmented(LogitSystem& system, double lambda, const std::vector<double>& t,
                                    const std::vector<double>& b, const StopWatch& watch) {
  return system.solve(lambda, &t, b, solver_bytes(watch));
}

/// The unit tangent at the last evaluated point, oriented along `previous`.
std::vector<double> tangent(LogitSystem& system, double lambda, const std::vector<double>& previous,
                            const StopWatch& watch) {
  std::vector<double> e(previous.size(), 0.0);
  e.back() = 1;
  std::vector<double> z = solve_augmented(system, lambda, previous, e, watch);
  const double length = norm2(z);
  for (double& x : z) x /= length;
  return z;
}

/// Figures of the point at the last evaluation of `system`.
QrePoint point_of(const MixedGame& mixed, const LogitSystem& system, double lambda, bool requested) {
  return qre_point(mixed, system.probabilities(), system.utilities(), lambda, requested);
}

/// Newton at fixed lambda from x (the square system without the lambda column).
bool solve_at_lambda(LogitSystem& system, std::vector<double>& x, const StopWatch& watch) {
  const int m = system.equations();
  const double lambda = x[static_cast<std::size_t>(m)];
  for (int it = 0; it < 30; ++it) {
    if (system.evaluate(x)) return true;
    std::vector<double> b = system.residuals();
    for (double& v : b) v = -v;
    std::vector<double> step;
    try {
      step = system.solve(lambda, nullptr, b, solver_bytes(watch));
    } catch (const SparseTooLarge&) {
      throw;
    } catch (const std::runtime_error&) {
      return false;
    }
    for (int k = 0; k < m; ++k) x[static_cast<std::size_t>(k)] += step[static_cast<std::size_t>(k)];
  }
  return system.evaluate(x);
}

}  // namespace

bool polish_qre(const MixedGame& mixed, double lambda, std::vector<double>& p, const StopWatch& watch) {
  LogitSystem system(mixed, true);
  const int m = system.equations();
  std::vector<double> x(static_cast<std::size_t>(m + 1));
  std::vector<double> u;
  mixed.expected_utilities(p, u);
  for (int i = 0; i < mixed.players(); ++i) {
    // Each normaliser from the player's most likely slot, whose equation then holds.
    int top = mixed.offset(i);
    for (int a = 0; a < mixed.action_count(i); ++a) {
      const int k = mixed.offset(i) + a;
      x[slot_index(k)] = std::log(std::max(p[slot_index(k)], 1e-300));
      if (p[slot_index(k)] > p[slot_index(top)]) top = k;
    }
    x[slot_index(mixed.size() + i)] = lambda * u[slot_index(top)] - x[slot_index(top)];
  }
  x[static_cast<std::size_t>(m)] = lambda;
  if (!solve_at_lambda(system, x, watch)) return false;
  p = system.probabilities();
  return true;
}

/// The path follower's state between runs: the last point x, its tangent t and the next
/// step h, so that a traced branch can be carried on to a larger lambda (the sub-games of
/// a game are traced one by one and then brought to a common end).
struct QrePathTracer::State {
  State(const MixedGame& mixed, const QreSettings& settings, StopWatch& watch)
      : mixed(mixed),
        settings(settings),
        watch(watch),
        system(mixed, settings.slot_blocks),
        recorder(mixed, branch, settings),
        oriented(settings.keep_orientation && mixed.without_symmetry()) {
    targets = settings.lambdas;
    std::sort(targets.begin(), targets.end());
  }
  const MixedGame& mixed;
  const QreSettings& settings;
  StopWatch& watch;
  LogitSystem system;
  QreBranch branch;
  BranchRecorder recorder;
  std::vector<double> targets;  ///< the requested lambdas, ascending
  std::vector<double> x, t;
  double h = 0;
  /// A turning point as the path met it, and the path's state just past it. Where sheets
  /// of the branch come close (clusters of a long chain, each folding, barely coupled), a
  /// step can land on an earlier part of the branch; from there the path would go round
  /// the same folds for ever. Meeting three recorded turning points again in a row shows
  /// that, and the path goes back to the first meeting of the third and on with shorter
  /// steps.
  struct Fold {
    double lambda = 0;   ///< where lambda turns, from the tangents at both ends of the step
    bool upward = true;  ///< lambda increases after it
    double sketch = 0;   ///< a fixed projection of the probabilities just past it
    int steps = 0;       ///< the path's state just past it: steps, x, t, h, the branch
    std::vector<double> x, t;
    double h = 0;
    int orientation = 0;
    BranchRecorder::Mark mark;
  };
  std::vector<Fold> folds;
  double caution = 1;   ///< the step limits' scale: halved at each retreat
  bool jumped = false;  ///< QreSettings::jump_back_after_fold done
  int orientation = 0;  ///< sign of det [J; t] along the branch (0: not known yet)
  /// Whether a change of that sign sends the step back (a game without symmetry).
  const bool oriented;
  /// Whether `fold` meets the recorded fold j again.
  bool same_fold(const Fold& fold, std::size_t j) const {
    const Fold& old = folds[j];
    return old.upward == fold.upward && std::abs(old.lambda - fold.lambda) <= 1e-9 * std::abs(fold.lambda) &&
           std::abs(old.sketch - fold.sketch) <= 1e-4 * (1 + std::abs(fold.sketch));
  }
  /// The turning point between x and `next` (tangents t and next_t).
  Fold fold_between(const std::vector<double>& next, const std::vector<double>& next_t) const;
  /// True when `fold` closes a loop; the path is then taken back to just past its first
  /// meeting of `fold` (x, t, h and the branch rewound) with halved step limits.
  bool retreat_from_loop(const Fold& fold);
  bool started = false;
  bool closed = false;  ///< stopped or lost: nothing more to trace

  void finish(StopReason stop, const std::string& message) {
    branch.solver_fallbacks = system.fallbacks();
    branch.band_fallbacks = system.band_fallbacks();
    (void)recorder.finish(stop, message);
    if (stop != StopReason::none) closed = true;
  }
  /// Starts the branch at lambda = 0; false when refused (memory, a stop).
  bool start();
  void run(double until);
};

QrePathTracer::State::Fold QrePathTracer::State::fold_between(const std::vector<double>& next,
                                                              const std::vector<double>& next_t) const {
  const auto lam = static_cast<std::size_t>(system.equations());
  // lambda(s) about the turn as a parabola through both ends' slopes over the step.
  double length = 0;
  for (std::size_t k = 0; k < x.size(); ++k) length += (next[k] - x[k]) * (next[k] - x[k]);
  length = std::sqrt(length);
  const double slope_change = next_t[lam] - t[lam];
  Fold fold;
  fold.lambda = slope_change != 0 ? x[lam] - t[lam] * t[lam] * length / (2 * slope_change) : next[lam];
  fold.upward = next_t[lam] > 0;
  // The system was last evaluated at `next`: its probabilities are exp of next's y.
  const std::vector<double>& p = system.probabilities();
  for (std::size_t k = 0; k < p.size(); ++k) fold.sketch += p[k] * std::sin(1.0 + static_cast<double>(k));
  return fold;
}

bool QrePathTracer::State::retreat_from_loop(const Fold& fold) {
  // A loop: this turning point and the two before it are three recorded ones, in a row.
  // (Two in a row also happen without a loop, where a cluster folds twice at one lambda
  // while another barely moves near its own fold.)
  const std::size_t n = folds.size();
  for (std::size_t j = 2; j + 2 < n; ++j) {
    if (!same_fold(fold, j) || !same_fold(folds[n - 1], j - 1) || !same_fold(folds[n - 2], j - 2)) continue;
    // Back to the first meeting of fold j, and on from there with half the step limits.
    const Fold& first = folds[j];
    if (first.x.empty()) {
      caution = 0;  // its state is gone: the caller ends the path
      return true;
    }
    branch.retraced_steps += branch.steps - first.steps;
    branch.turning_points -= static_cast<int>(folds.size() - 1 - j);
    branch.steps = first.steps;
    ++branch.retreats;
    x = first.x;
    t = first.t;
    orientation = first.orientation;
    caution /= 2;
    h = first.h * caution;
    (void)system.evaluate(x);
    recorder.rewind(first.mark, system.probabilities());
    folds.resize(j + 1);
    return true;
  }
  return false;
}

bool QrePathTracer::State::start() {
  started = true;
  branch.payoff_range = payoff_range(mixed.game());
  const int m = system.equations();
  const auto lam = static_cast<std::size_t>(m);
  // Unknowns, the Jacobian's entries and UMFPACK's factors: refuse before allocating.
  const std::size_t estimate = static_cast<std::size_t>(mixed.size()) * 400 + 4096;
  if (watch.would_exceed_memory(estimate) || watch.should_stop()) {
    branch.stop = watch.reason();
    branch.message = watch.message();
    closed = true;
    return false;
  }
  x = system.start();
  (void)system.evaluate(x);
  t.assign(x.size(), 0.0);
  t[lam] = 1;
  t = tangent(system, 0.0, t, watch);
  orientation = system.determinant_sign();
  recorder.record(point_of(mixed, system, 0.0, !targets.empty() && targets.front() == 0));
  h = settings.first_step;
  return true;
}

void QrePathTracer::State::run(double until) {
  const double range = branch.payoff_range > 0 ? branch.payoff_range : 1.0;
  const int m = system.equations();
  const auto lam = static_cast<std::size_t>(m);
  const double last_target = std::max(targets.empty() ? 0 : targets.back(), until);
  // Where the step may land exactly: the requested lambdas and the end asked for.
  std::vector<double> aims = targets;
  if (until > 0) aims.push_back(until);
  branch.ended = false;
  if (branch.steps > 0 && x[lam] >= last_target && branch.points.back().regret <= settings.end_regret * range) {
    branch.ended = true;  // already there
    return finish(StopReason::none, "");
  }
  for (;;) {
    if (watch.count_node() || watch.should_stop()) return finish(watch.reason(), watch.message());
    // A requested lambda within the predictor's reach: the step lands on it exactly (the
    // predictor to it along the tangent, the corrector on the hyperplane lambda = aim),
    // so that each crossing is solved on the sheet the path is on, also by a fold.
    double aim = std::numeric_limits<double>::quiet_NaN();
    const double reach = x[lam] + h * t[lam];
    for (double target : aims) {
      const bool ahead = t[lam] > 0 ? (x[lam] < target && target <= reach) : (reach <= target && target < x[lam]);
      if (ahead && (std::isnan(aim) || std::abs(target - x[lam]) < std::abs(aim - x[lam]))) aim = target;
    }
    const bool aimed = !std::isnan(aim);
    const double step = aimed ? (aim - x[lam]) / t[lam] : h;
    std::vector<double> row = t;
    if (aimed) {
      std::fill(row.begin(), row.end(), 0.0);
      row[lam] = 1;
    }
    // Predictor along the tangent, corrector by Newton on [H; row.(x - predicted)] = 0.
    std::vector<double> predicted(x.size());
    for (std::size_t k = 0; k < x.size(); ++k) predicted[k] = x[k] + step * t[k];
    if (aimed) predicted[lam] = aim;
    std::vector<double> corrected = predicted;
    bool converged = false;
    int iterations = 0;
    double previous_move = 0;
    for (; iterations < settings.max_newton; ++iterations) {
      const bool within = system.evaluate(corrected);
      double offset = 0;
      for (std::size_t k = 0; k < x.size(); ++k) offset += row[k] * (corrected[k] - predicted[k]);
      if (within && std::abs(offset) <= 1e-12 * (1 + step)) {
        converged = true;
        break;
      }
      std::vector<double> b = system.residuals();
      b.push_back(offset);
      for (double& v : b) v = -v;
      std::vector<double> move;
      try {
        move = solve_augmented(system, corrected[lam], row, b, watch);
      } catch (const SparseTooLarge&) {
        throw;
      } catch (const std::runtime_error&) {
        break;  // singular here: a shorter step
      }
      const double length = norm2(move);
      // A corrector that moves far against the step, or contracts slowly, may be
      // converging to another branch near by: the step is retried shorter.
      if ((iterations == 0 && length > std::max(kMaxFirstMove * std::abs(step), 1e-10)) ||
          (iterations > 0 && length > kMaxContraction * previous_move)) {
        break;
      }
      previous_move = length;
      for (std::size_t k = 0; k < x.size(); ++k) corrected[k] += move[k];
      if (aimed) corrected[lam] = aim;  // on the hyperplane exactly, not to rounding
    }
    branch.newton_iterations += iterations;
    if (!converged || !std::isfinite(corrected[lam])) {
      h /= 2;
      if (h < settings.min_step) {
        return finish(StopReason::path_lost, "the path was lost at lambda " + std::to_string(x[lam]) +
                                                 ": the corrector failed down to the smallest step");
      }
      continue;
    }
    const std::vector<double> next_t = tangent(system, corrected[lam], t, watch);
    // Along the branch the sign of det [J; t] stays put (the tangent's orientation through
    // turning points too); it changes where the step crossed a branch point, or jumped
    // across a narrow gap between two sheets: a long chain's barely coupled clusters
    // folding at nearly one lambda, where no other test sees anything, since both sheets
    // are close and run alike (on the hub day that step led into loops). Branch points
    // come from symmetries: in a game without one, a change is a jump, and the step is
    // retried shorter. In a game with one it may be a branch point, which the path must
    // cross straight on: retried shorter, it would slip onto the side branch (as small
    // symmetric games showed), so it is only counted.
    const int sign = system.determinant_sign();
    const bool flipped = sign != 0 && orientation != 0 && sign != orientation;
    if (flipped && oriented && h > settings.min_step) {
      ++branch.sign_rejections;
      h /= 2;
      continue;
    }
    double cosine = 0;
    for (std::size_t k = 0; k < t.size(); ++k) cosine += t[k] * next_t[k];
    // Where the branch bends sharply (near a turning point, or where another branch
    // passes close), a long step could cut the corner onto the other branch.
    // In log-probabilities a jump to a nearby branch can look smooth (the dominated
    // slots' coordinates swamp the norm), but the probabilities themselves jump: no step
    // may move any probability by more than kMaxProbabilityMove.
    double p_move = 0;
    for (std::size_t k = 0; k < static_cast<std::size_t>(mixed.size()); ++k) {
      p_move = std::max(p_move, std::abs(std::exp(corrected[k]) - std::exp(x[k])));
    }
    // The turn and the probabilities' move grow about linearly with the step: the next
    // step is scaled to bring both to kStepMargin of their limits (which halving and
    // doubling alone overshoot, one rejected step in three).
    const double turn = std::acos(std::clamp(cosine, -1.0, 1.0));
    const double max_turn = caution * (oriented ? kOrientedTurn : 1.0) * kMaxTurn;
    const double max_move = caution * (oriented ? kOrientedMove : 1.0) * kMaxProbabilityMove;
    const double fits = std::min(turn > 0 ? kStepMargin * max_turn / turn : 1e300,
                                 p_move > 0 ? kStepMargin * max_move / p_move : 1e300);
    if ((turn > max_turn || p_move > max_move) && h > settings.min_step) {
      h *= std::clamp(fits, 0.1, 0.5);
      continue;
    }
    // A requested lambda the corrector carried the step across: retried shorter, until
    // the predictor reaches it and the step lands on it.
    const bool missed = !aimed && std::any_of(aims.begin(), aims.end(), [&](double target) {
      return (x[lam] < target && target <= corrected[lam]) || (corrected[lam] <= target && target < x[lam]);
    });
    if (missed && h > settings.min_step) {
      h /= 2;
      continue;
    }
    const bool turned = (next_t[lam] > 0) != (t[lam] > 0);
    Fold fold;
    if (turned) {
      fold = fold_between(corrected, next_t);
      if (retreat_from_loop(fold)) {
        if (caution < 1.0 / 8) {
          return finish(StopReason::path_lost, "the path was lost at lambda " + std::to_string(fold.lambda) +
                                                   ": it came back to turning points it had passed (a loop), also "
                                                   "with its step limits halved three times");
        }
        continue;
      }
    }
    ++branch.steps;
    if (turned) ++branch.turning_points;
    if (flipped) ++branch.branch_points;
    if (sign != 0) orientation = sign;
    // The system was last evaluated at `corrected` (the corrector's converged test), so
    // the point's figures are read from it as it is.
    x = corrected;
    t = next_t;
    const bool requested = aimed && std::binary_search(targets.begin(), targets.end(), aim);
    recorder.record(point_of(mixed, system, x[lam], requested));
    const double growth = iterations <= 2 ? 2 : iterations <= 4 ? 1.25 : 0.75;
    if (!aimed) h = std::min(settings.max_step, h * std::max(0.5, std::min(growth, fits)));
    if (turned) {
      fold.steps = branch.steps;
      fold.x = x;
      fold.t = t;
      fold.h = h;
      fold.orientation = orientation;
      fold.mark = recorder.mark();
      folds.push_back(std::move(fold));
      if (branch.turning_points == settings.jump_back_after_fold && folds.size() >= 4 && !jumped) {
        jumped = true;
        const Fold& earlier = folds[folds.size() - 4];
        x = earlier.x;
        t = earlier.t;
        h = earlier.h;
        orientation = earlier.orientation;
        (void)system.evaluate(x);
      }
      // The states of old turning points go (a loop back to one of them ends the path).
      if (folds.size() > kFoldStates) {
        Fold& old = folds[folds.size() - 1 - kFoldStates];
        std::vector<double>().swap(old.x);
        std::vector<double>().swap(old.t);
      }
    }
    const QrePoint& here = branch.points.back();
    if (x[lam] >= last_target && here.regret <= settings.end_regret * range) {
      branch.ended = true;
      return finish(StopReason::none, "");
    }
    if (x[lam] >= settings.max_lambda) {
      return finish(StopReason::lambda_limit,
                    "lambda reached max-lambda " + std::to_string(settings.max_lambda) + " before the end regret");
    }
  }
}

QrePathTracer::QrePathTracer(const MixedGame& mixed, const QreSettings& settings, StopWatch& watch)
    : state_(std::make_unique<State>(mixed, settings, watch)) {}

QrePathTracer::~QrePathTracer() = default;

const QreBranch& QrePathTracer::run(double until) {
  State& s = *state_;
  if (s.closed) return s.branch;
  try {
    if (!s.started && !s.start()) return s.branch;
    s.run(until);
  } catch (const SparseTooLarge& e) {
    s.finish(StopReason::memory_limit, e.what());
  } catch (const std::runtime_error& e) {
    // A singular tangent system: the branch bifurcates or the game is degenerate here.
    s.finish(StopReason::path_lost, std::string("the path was lost: ") + e.what());
  }
  return s.branch;
}

const QreBranch& QrePathTracer::branch() const { return state_->branch; }

QreBranch trace_qre_branch(const MixedGame& mixed, const QreSettings& settings, StopWatch& watch) {
  QrePathTracer tracer(mixed, settings, watch);
  return tracer.run(0);
}

namespace {

/// The product of one point of each sub-game (all at lambda, or near it) in the whole
/// game's layout: figures add up, regrets and residuals are the largest.
QrePoint product_point(const MixedGame& whole, const std::vector<MixedGame>& parts,
                       const std::vector<const QrePoint*>& points, bool requested) {
  QrePoint out;
  out.p.assign(static_cast<std::size_t>(whole.size()), 0.0);
  out.requested = requested;
  for (std::size_t c = 0; c < parts.size(); ++c) {
    const QrePoint& q = *points[c];
    const MixedGame& part = parts[c];
    for (int k = 0; k < part.players(); ++k) {
      // Sub-game players are whole-game vehicles, and the whole game's players are its vehicles.
      const auto to = static_cast<std::ptrdiff_t>(whole.offset(part.vehicle(k)));
      const auto from = q.p.begin() + part.offset(k);
      std::copy(from, from + part.action_count(k), out.p.begin() + to);
    }
    out.lambda = std::max(out.lambda, q.lambda);
    out.welfare += q.welfare;
    out.potential += q.potential;
    out.regret = std::max(out.regret, q.regret);
    out.residual = std::max(out.residual, q.residual);
  }
  return out;
}

}  // namespace

QreBranch trace_qre_subgames(const MixedGame& whole, const std::vector<std::vector<int>>& groups,
                             const QreSettings& settings, StopWatch& watch) {
  std::vector<MixedGame> parts;
  parts.reserve(groups.size());
  for (const std::vector<int>& group : groups) parts.emplace_back(whole.game(), group);
  std::vector<std::unique_ptr<QrePathTracer>> tracers;
  tracers.reserve(parts.size());
  for (const MixedGame& part : parts) tracers.push_back(std::make_unique<QrePathTracer>(part, settings, watch));

  // Each to its own end, then all to the largest end lambda (a sub-game carried on may end
  // later still, when its regret is not yet small enough there: a few rounds at most).
  double common = 0;
  for (int round = 0; round < 8; ++round) {
    const bool stopped =
        std::any_of(tracers.begin(), tracers.end(), [&](const auto& t) { return !t->run(common).ended; });
    if (stopped) break;
    double largest = 0;
    for (const auto& tracer : tracers) largest = std::max(largest, tracer->branch().points.back().lambda);
    if (std::all_of(tracers.begin(), tracers.end(),
                    [&](const auto& t) { return t->branch().points.back().lambda == largest; })) {
      break;
    }
    common = largest;
  }

  QreBranch out;
  out.payoff_range = payoff_range(whole.game());
  out.end_profile = whole.game().preferred_profile();
  out.end_is_equilibrium = true;
  out.ended = true;
  out.settled.assign(static_cast<std::size_t>(whole.players()), 0.0);
  for (std::size_t c = 0; c < parts.size(); ++c) {
    const QreBranch& b = tracers[c]->branch();
    out.steps += b.steps;
    out.turning_points += b.turning_points;
    out.newton_iterations += b.newton_iterations;
    out.solver_fallbacks += b.solver_fallbacks;
    out.band_fallbacks += b.band_fallbacks;
    out.retreats += b.retreats;
    out.sign_rejections += b.sign_rejections;
    out.branch_points += b.branch_points;
    out.retraced_steps += b.retraced_steps;
    out.ended = out.ended && b.ended;
    if (out.stop == StopReason::none && b.stop != StopReason::none) {
      out.stop = b.stop;
      out.message = b.message + " (in the sub-game of " + std::to_string(parts[c].players()) + " vehicles from " +
                    whole.game().vehicle(parts[c].vehicle(0)).id + ")";
    }
    if (b.points.empty()) {
      out.end_is_equilibrium = false;
      continue;
    }
    out.end_is_equilibrium = out.end_is_equilibrium && b.end_is_equilibrium;
    for (int k = 0; k < parts[c].players(); ++k) {
      const auto i = static_cast<std::size_t>(parts[c].vehicle(k));
      out.end_profile[i] = b.end_profile[i];
      out.settled[i] = b.settled[static_cast<std::size_t>(k)];
    }
  }
  if (out.ended && std::any_of(tracers.begin(), tracers.end(), [&](const auto& t) {
        return t->branch().points.back().lambda != tracers.front()->branch().points.back().lambda;
      })) {
    out.ended = false;
    out.stop = StopReason::path_lost;
    out.message = "the sub-games' branches did not come to a common end lambda";
  }
  // The whole branch's points: lambda = 0, each requested lambda where every sub-game
  // crosses it first, and the end.
  const bool started =
      std::all_of(tracers.begin(), tracers.end(), [](const auto& t) { return !t->branch().points.empty(); });
  if (started) {
    std::vector<const QrePoint*> at(parts.size());
    for (std::size_t c = 0; c < parts.size(); ++c) at[c] = &tracers[c]->branch().points.front();
    out.points.push_back(product_point(whole, parts, at, at.front()->requested));
    std::vector<double> targets = settings.lambdas;
    std::sort(targets.begin(), targets.end());
    targets.erase(std::unique(targets.begin(), targets.end()), targets.end());
    for (double target : targets) {
      if (target == 0) continue;
      bool everywhere = true;
      for (std::size_t c = 0; c < parts.size() && everywhere; ++c) {
        const std::vector<QrePoint>& points = tracers[c]->branch().points;
        const auto first = std::find_if(points.begin(), points.end(),
                                        [&](const QrePoint& p) { return p.requested && p.lambda == target; });
        everywhere = first != points.end();
        if (everywhere) at[c] = &*first;
      }
      if (everywhere) out.points.push_back(product_point(whole, parts, at, true));
    }
    if (out.ended) {
      for (std::size_t c = 0; c < parts.size(); ++c) at[c] = &tracers[c]->branch().points.back();
      QrePoint end = product_point(whole, parts, at, false);
      if (end.lambda != out.points.back().lambda) {
        out.points.push_back(std::move(end));
      } else {
        out.points.back().regret = end.regret;
      }
    }
  }
  for (std::size_t c = 0; c < parts.size(); ++c) {
    out.subgames.push_back(tracers[c]->branch());
    out.subgame_vehicles.push_back(parts[c].vehicles());
  }
  return out;
}

}  // namespace platoon
