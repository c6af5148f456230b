// The engine `path`: the principal logit branch by arclength continuation in
// log-probabilities, each linear system solved by UMFPACK.
#include <algorithm>
#include <cmath>
#include <limits>

#include "solvers/logit/logit.hpp"
#include "solvers/logit/qre_points.hpp"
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

/// The logit equations H(y, c, lambda) = 0 in the unknowns y (log-probabilities, flat),
/// c (one normaliser per vehicle) and lambda:
///   y_i(a) - lambda u_i(a, p_-i) + c_i = 0   for every (i, a),
///   sum_a exp(y_i(a)) - 1 = 0                for every i,
/// m = n + N equations in m + 1 unknowns. The utilities' slopes in the others' slot
/// probabilities are sparse (same slot, shared edge), and so is the Jacobian.
class LogitSystem {
 public:
  explicit LogitSystem(const MixedGame& mixed)
      : mixed_(mixed), n_(mixed.size()), players_(mixed.game().vehicle_count()), m_(n_ + players_) {
    owner_.resize(static_cast<std::size_t>(n_));
    for (int i = 0; i < players_; ++i) {
      for (int a = 0; a < mixed.game().action_count(i); ++a) owner_[slot_index(mixed.offset(i) + a)] = i;
    }
  }
  int equations() const { return m_; }
  int lambda_index() const { return m_; }

  /// The start of the branch: everyone uniform at lambda = 0.
  std::vector<double> start() const {
    std::vector<double> x(static_cast<std::size_t>(m_ + 1), 0.0);
    for (int k = 0; k < n_; ++k) {
      const double count = mixed_.game().action_count(owner_[static_cast<std::size_t>(k)]);
      x[static_cast<std::size_t>(k)] = -std::log(count);
      x[slot_index(n_ + owner_[slot_index(k)])] = std::log(count);
    }
    return x;
  }

  /// p, u, the slopes and H at x; returns whether every row is within its tolerance.
  bool evaluate(const std::vector<double>& x) {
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
    for (int k = 0; k < n_; ++k) {
      const auto kk = static_cast<std::size_t>(k);
      a.add(k, k, 1.0);
      a.add(k, n_ + owner_[kk], 1.0);
      if (lambda_column) a.add(k, m_, -u_[kk]);
      a.add(n_ + owner_[kk], k, p_[kk]);
    }
    const std::vector<SlotPair>& pairs = mixed_.slot_pairs();
    for (std::size_t e = 0; e < pairs.size(); ++e) {
      const SlotPair pair = pairs[e];
      a.add(pair.first, pair.second, -lambda * slopes_[e] * p_[slot_index(pair.second)]);
      a.add(pair.second, pair.first, -lambda * slopes_[e] * p_[slot_index(pair.first)]);
    }
  }

  /// The orderings of the bordered system and of the square one at fixed lambda: their
  /// patterns stay put along the path (the tangent row's zeros aside), so each is
  /// analysed once.
  SymbolicCache& bordered_analysis() const { return bordered_analysis_; }
  SymbolicCache& square_analysis() const { return square_analysis_; }

  const std::vector<double>& residuals() const { return h_; }
  const std::vector<double>& probabilities() const { return p_; }
  const std::vector<double>& utilities() const { return u_; }

 private:
  const MixedGame& mixed_;
  int n_, players_, m_;
  std::vector<int> owner_;
  std::vector<double> p_, u_, h_;
  std::vector<double> slopes_;
  mutable SymbolicCache bordered_analysis_, square_analysis_;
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
std::vector<double> solve_augmented(const LogitSystem& system, double lambda, const std::vector<double>& t,
                                    const std::vector<double>& b, const StopWatch& watch) {
  const int m = system.equations();
  SparseMatrix a(m + 1);
  system.add_jacobian(a, lambda, true);
  for (int k = 0; k <= m; ++k) {
    if (t[static_cast<std::size_t>(k)] != 0) a.add(m, k, t[static_cast<std::size_t>(k)]);
  }
  return a.solve(b, solver_bytes(watch), nullptr, &system.bordered_analysis());
}

/// The unit tangent at the last evaluated point, oriented along `previous`.
std::vector<double> tangent(const LogitSystem& system, double lambda, const std::vector<double>& previous,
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
    SparseMatrix a(m);
    system.add_jacobian(a, lambda, false);
    std::vector<double> b = system.residuals();
    for (double& v : b) v = -v;
    std::vector<double> step;
    try {
      step = a.solve(b, solver_bytes(watch), nullptr, &system.square_analysis());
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
  LogitSystem system(mixed);
  const int m = system.equations();
  std::vector<double> x(static_cast<std::size_t>(m + 1));
  std::vector<double> u;
  mixed.expected_utilities(p, u);
  const Game& game = mixed.game();
  for (int i = 0; i < game.vehicle_count(); ++i) {
    // Each normaliser from the vehicle's most likely slot, whose equation then holds.
    int top = mixed.offset(i);
    for (int a = 0; a < game.action_count(i); ++a) {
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

QreBranch trace_qre_branch(const MixedGame& mixed, const QreSettings& settings, StopWatch& watch) {
  const Game& game = mixed.game();
  QreBranch branch;
  branch.payoff_range = payoff_range(game);
  const double range = branch.payoff_range > 0 ? branch.payoff_range : 1.0;
  std::vector<double> targets = settings.lambdas;
  std::sort(targets.begin(), targets.end());
  const double last_target = targets.empty() ? 0 : targets.back();

  LogitSystem system(mixed);
  const int m = system.equations();
  const auto lam = static_cast<std::size_t>(m);
  // Unknowns, the Jacobian's entries and UMFPACK's factors: refuse before allocating.
  const std::size_t estimate = static_cast<std::size_t>(mixed.size()) * 400 + 4096;
  if (watch.would_exceed_memory(estimate) || watch.should_stop()) {
    branch.stop = watch.reason();
    branch.message = watch.message();
    return branch;
  }
  std::vector<double> x = system.start();
  (void)system.evaluate(x);
  std::vector<double> t(x.size(), 0.0);
  t[lam] = 1;
  BranchRecorder recorder(mixed, branch);
  const auto record = [&](QrePoint point) { recorder.record(std::move(point)); };
  const auto finish = [&](StopReason stop, const std::string& message) { return recorder.finish(stop, message); };

  try {
    t = tangent(system, 0.0, t, watch);
    record(point_of(mixed, system, 0.0, !targets.empty() && targets.front() == 0));
    double h = settings.first_step;
    for (;;) {
      if (watch.count_node() || watch.should_stop()) return finish(watch.reason(), watch.message());
      // A requested lambda within the predictor's reach: the step lands on it exactly (the
      // predictor to it along the tangent, the corrector on the hyperplane lambda = aim),
      // so that each crossing is solved on the sheet the path is on, also by a fold.
      double aim = std::numeric_limits<double>::quiet_NaN();
      const double reach = x[lam] + h * t[lam];
      for (double target : targets) {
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
      if ((cosine < kMinCosine || p_move > kMaxProbabilityMove) && h > settings.min_step) {
        h /= 2;
        continue;
      }
      // A requested lambda the corrector carried the step across: retried shorter, until
      // the predictor reaches it and the step lands on it.
      const bool missed = !aimed && std::any_of(targets.begin(), targets.end(), [&](double target) {
        return (x[lam] < target && target <= corrected[lam]) || (corrected[lam] <= target && target < x[lam]);
      });
      if (missed && h > settings.min_step) {
        h /= 2;
        continue;
      }
      ++branch.steps;
      if ((next_t[lam] > 0) != (t[lam] > 0)) ++branch.turning_points;
      (void)system.evaluate(corrected);
      x = corrected;
      t = next_t;
      record(point_of(mixed, system, x[lam], aimed));
      const QrePoint& here = branch.points.back();
      if (x[lam] >= last_target && here.regret <= settings.end_regret * range) {
        branch.ended = true;
        return finish(StopReason::none, "");
      }
      if (x[lam] >= settings.max_lambda) {
        return finish(StopReason::lambda_limit,
                      "lambda reached max-lambda " + std::to_string(settings.max_lambda) + " before the end regret");
      }
      h = std::min(settings.max_step, iterations <= 2 ? 2 * h : iterations <= 4 ? 1.25 * h : 0.75 * h);
    }
  } catch (const SparseTooLarge& e) {
    return finish(StopReason::memory_limit, e.what());
  } catch (const std::runtime_error& e) {
    // A singular tangent system: the branch bifurcates or the game is degenerate here.
    return finish(StopReason::path_lost, std::string("the path was lost: ") + e.what());
  }
}

}  // namespace platoon
