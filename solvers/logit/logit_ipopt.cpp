// The engine `ipopt`: at each lambda of a grid, the logit equilibrium as the maximiser of
// the entropy-regularised potential E_p[Phi] + (1/lambda) sum_i H(p_i) over the product of
// simplices, by Ipopt (exact gradient and sparse Hessian), warm-started from the last one.
#include <IpIpoptApplication.hpp>
#include <IpTNLP.hpp>

#include <algorithm>
#include <cmath>
#include <mutex>

#include "solvers/logit/logit.hpp"
#include "solvers/logit/qre_points.hpp"

namespace platoon {
namespace {

using Ipopt::Index;
using Ipopt::Number;

std::size_t at(Index k) { return static_cast<std::size_t>(k); }

/// A point whose fixed-point residual is above this is polished by Newton.
constexpr double kPolishAbove = 1e-9;
/// The most a probability may move between consecutive lambdas (as the path's steps), and
/// the smallest ratio of consecutive lambdas the grid is refined to before a larger move is
/// accepted as a jump.
constexpr double kMaxProbabilityMove = 0.05;
constexpr double kMinRatio = 1 + 1e-7;

/// Ipopt 3.11 with MUMPS keeps global state (MUMPS's Fortran module data among it): one
/// solve at a time in the process, whatever thread asks.
std::mutex& ipopt_mutex() {
  static std::mutex m;
  return m;
}

/// Minimises f(y) = -lambda E_p[Phi] + sum p y over log-probabilities y (p = e^y), subject
/// to sum_a p_i(a) = 1 for every vehicle: lambda times the negated regularised potential,
/// the same stationary points, and no 1/lambda at lambda = 0. In log-probabilities the
/// entropy keeps every p positive by itself, so there are no bounds, and no barrier to
/// distort the probabilities of 1e-10 that logit equilibria have (in p with bounds p >= 0,
/// Ipopt stalled at lambda = 1 on the 20-vehicle instance). Since dE[Phi]/dp_i(a) = u_i(a)
/// and u_i(a) does not depend on p_i: grad_k = p_k (y_k + 1 - lambda u_k), the Hessian's
/// diagonal p_k (y_k + 2 - lambda u_k) plus the constraints' multiplier times p_k, and its
/// only off-diagonal entries -lambda p_a p_b du_a/dp_b, one per slot pair.
class EntropicPotential : public Ipopt::TNLP {
 public:
  EntropicPotential(const MixedGame& mixed, StopWatch& watch) : mixed_(mixed), watch_(watch) {
    owner_.resize(static_cast<std::size_t>(mixed.size()));
    for (int i = 0; i < mixed.players(); ++i) {
      for (int a = 0; a < mixed.action_count(i); ++a) owner_[at(mixed.offset(i) + a)] = i;
    }
  }

  void set_lambda(double lambda) { lambda_ = lambda; }
  /// The start of the next solve (log-probabilities) and its multipliers: the last answer.
  std::vector<double> y, multipliers;
  bool warm = false;
  int iterations = 0;

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac_g, Index& nnz_h_lag, IndexStyleEnum& style) override {
    n = mixed_.size();
    m = mixed_.players();
    nnz_jac_g = n;
    nnz_h_lag = n + static_cast<Index>(mixed_.slot_pairs().size());
    style = C_STYLE;
    return true;
  }

  bool get_bounds_info(Index n, Number* x_l, Number* x_u, Index m, Number* g_l, Number* g_u) override {
    std::fill(x_l, x_l + n, -1e19);
    std::fill(x_u, x_u + n, 1e19);
    std::fill(g_l, g_l + m, 1.0);
    std::fill(g_u, g_u + m, 1.0);
    return true;
  }

  bool get_starting_point(Index, bool init_x, Number* x0, bool, Number*, Number*, Index, bool init_lambda,
                          Number* lambda0) override {
    if (init_x) std::copy(y.begin(), y.end(), x0);
    if (init_lambda) {
      if (!warm) return false;
      std::copy(multipliers.begin(), multipliers.end(), lambda0);
    }
    return true;
  }

  bool eval_f(Index n, const Number* x, bool, Number& value) override {
    set_point(n, x, false);
    value = -lambda_ * mixed_.expected_figures(p_).potential;
    for (Index k = 0; k < n; ++k) value += p_[at(k)] * x[k];
    return std::isfinite(value);
  }

  bool eval_grad_f(Index n, const Number* x, bool, Number* grad) override {
    set_point(n, x, false);
    for (Index k = 0; k < n; ++k) grad[k] = p_[at(k)] * (x[k] + 1 - lambda_ * utilities_[at(k)]);
    return true;
  }

  bool eval_g(Index n, const Number* x, bool, Index m, Number* g) override {
    set_point(n, x, false);
    std::fill(g, g + m, 0.0);
    for (Index k = 0; k < n; ++k) g[owner_[at(k)]] += p_[at(k)];
    return true;
  }

  bool eval_jac_g(Index n, const Number* x, bool, Index, Index, Index* rows, Index* columns, Number* values) override {
    if (values == nullptr) {
      for (Index k = 0; k < n; ++k) {
        rows[k] = owner_[at(k)];
        columns[k] = k;
      }
      return true;
    }
    set_point(n, x, false);
    std::copy(p_.begin(), p_.end(), values);
    return true;
  }

  bool eval_h(Index n, const Number* x, bool, Number factor, Index, const Number* multiplier, bool, Index, Index* rows,
              Index* columns, Number* values) override {
    const std::vector<SlotPair>& pairs = mixed_.slot_pairs();
    if (values == nullptr) {
      for (Index k = 0; k < n; ++k) rows[k] = columns[k] = k;
      for (std::size_t e = 0; e < pairs.size(); ++e) {
        rows[at(n) + e] = pairs[e].second;  // the lower triangle
        columns[at(n) + e] = pairs[e].first;
      }
      return true;
    }
    set_point(n, x, true);
    for (Index k = 0; k < n; ++k) {
      const double pk = p_[at(k)];
      values[k] = factor * pk * (x[k] + 2 - lambda_ * utilities_[at(k)]) + multiplier[owner_[at(k)]] * pk;
    }
    for (std::size_t e = 0; e < pairs.size(); ++e) {
      values[at(n) + e] =
          -factor * lambda_ * slopes_[e] * p_[static_cast<std::size_t>(pairs[e].first)] * p_[at(pairs[e].second)];
    }
    return true;
  }

  void finalize_solution(Ipopt::SolverReturn, Index n, const Number* x, const Number*, const Number*, Index m,
                         const Number*, const Number* lambda, Number, const Ipopt::IpoptData*,
                         Ipopt::IpoptCalculatedQuantities*) override {
    y.assign(x, x + n);
    multipliers.assign(lambda, lambda + m);
  }

  bool intermediate_callback(Ipopt::AlgorithmMode, Index, Number, Number, Number, Number, Number, Number, Number,
                             Number, Index, const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    ++iterations;
    return !(watch_.count_node() || watch_.should_stop());
  }

  /// The probabilities of the last answer.
  std::vector<double> probabilities() const {
    std::vector<double> p(y.size());
    for (std::size_t k = 0; k < y.size(); ++k) p[k] = std::exp(y[k]);
    return p;
  }

 private:
  /// p, u (and the slopes) at x, computed once per point.
  void set_point(Index n, const Number* x, bool slopes) {
    const bool same = have_ && std::equal(x, x + n, x_.begin());
    if (same && (have_slopes_ || !slopes)) return;
    x_.assign(x, x + n);
    p_.resize(at(n));
    for (Index k = 0; k < n; ++k) p_[at(k)] = std::exp(x[k]);
    mixed_.expected_utilities(p_, utilities_, slopes ? &slopes_ : nullptr);
    have_ = true;
    have_slopes_ = slopes;
  }

  const MixedGame& mixed_;
  StopWatch& watch_;
  std::vector<int> owner_;
  double lambda_ = 0;
  std::vector<double> x_, p_, utilities_, slopes_;
  bool have_ = false, have_slopes_ = false;
};

/// The requested lambdas, ascending, each once.
std::vector<double> sorted_lambdas(const QreSettings& settings) {
  std::vector<double> out = settings.lambdas;
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

}  // namespace

QreBranch maximise_qre_grid(const MixedGame& mixed, const QreSettings& settings, StopWatch& watch) {
  const Game& game = mixed.game();
  QreBranch branch;
  branch.payoff_range = payoff_range(game);
  const double range = branch.payoff_range > 0 ? branch.payoff_range : 1.0;
  BranchRecorder recorder(mixed, branch, settings);
  // Ipopt's KKT system (the Hessian's pattern twice over) and MUMPS's factors.
  const std::size_t estimate = (static_cast<std::size_t>(mixed.size()) + mixed.slot_pairs().size()) * 200 + 4096;
  if (watch.would_exceed_memory(estimate) || watch.should_stop())
    return recorder.finish(watch.reason(), watch.message());

  const std::lock_guard<std::mutex> lock(ipopt_mutex());
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  app->Options()->SetIntegerValue("print_level", 0);
  app->Options()->SetStringValue("sb", "yes");
  app->Options()->SetNumericValue("tol", settings.ipopt_tolerance);
  app->Options()->SetIntegerValue("max_iter", 3000);
  app->Options()->SetStringValue("hessian_approximation", "exact");
  if (app->Initialize() != Ipopt::Solve_Succeeded) {
    return recorder.finish(StopReason::path_lost, "Ipopt did not initialise");
  }
  Ipopt::SmartPtr<EntropicPotential> nlp = new EntropicPotential(mixed, watch);
  for (double p : mixed.uniform()) nlp->y.push_back(std::log(p));  // the start of the first solve

  const std::vector<double> requested = sorted_lambdas(settings);
  const double last_target = requested.empty() ? 0 : requested.back();
  const std::vector<double> uniform = mixed.uniform();
  std::vector<double> u;
  mixed.expected_utilities(uniform, u);
  recorder.record(qre_point(mixed, uniform, u, 0.0, !requested.empty() && requested.front() == 0));
  std::size_t next_requested = !requested.empty() && requested.front() == 0 ? 1 : 0;
  double previous = 0;  // the last lambda solved
  std::vector<double> previous_p = mixed.uniform();
  double grid = settings.grid_first;
  for (;;) {
    if (watch.should_stop()) return recorder.finish(watch.reason(), watch.message());
    // The next lambda: the next grid point or the next requested one, whichever comes first.
    const bool is_requested = next_requested < requested.size() && requested[next_requested] <= grid;
    double lambda = is_requested ? requested[next_requested] : grid;
    // Warm starts are local: where the answer moves far from the last one, the step to the
    // next lambda is halved (geometrically) until no probability moves by more than
    // kMaxProbabilityMove, or the step is below kMinRatio; only then is the move accepted
    // (and counted as a jump: the maximiser left the branch it was on).
    const std::vector<double> start_y = nlp->y, start_multipliers = nlp->multipliers;
    const bool start_warm = nlp->warm;
    std::vector<double> p;
    bool jumped = false;
    for (;;) {
      nlp->set_lambda(lambda);
      if (nlp->warm) app->Options()->SetStringValue("warm_start_init_point", "yes");
      const Ipopt::ApplicationReturnStatus status = app->OptimizeTNLP(nlp);
      branch.newton_iterations = nlp->iterations;
      if (status == Ipopt::User_Requested_Stop) return recorder.finish(watch.reason(), watch.message());
      const bool failed = status != Ipopt::Solve_Succeeded && status != Ipopt::Solved_To_Acceptable_Level;
      const double shorter = previous > 0 ? std::sqrt(previous * lambda) : lambda / 2;
      const bool can_shorten = shorter > previous * kMinRatio && !(previous == 0 && lambda < 1e-9);
      if (failed) {
        // A warm start Ipopt cannot use (it may even declare the simplices infeasible):
        // once more from the same point without its multipliers, then a shorter step.
        if (nlp->warm) {
          nlp->y = start_y;
          nlp->warm = false;
          continue;
        }
        if (!can_shorten) {
          return recorder.finish(StopReason::path_lost, "Ipopt failed (status " +
                                                            std::to_string(static_cast<int>(status)) + ") at lambda " +
                                                            std::to_string(lambda));
        }
      } else {
        p = nlp->probabilities();
        double move = 0;
        for (std::size_t k = 0; k < p.size(); ++k) move = std::max(move, std::abs(p[k] - previous_p[k]));
        if (move <= kMaxProbabilityMove) break;
        if (!can_shorten) {
          jumped = true;
          break;
        }
      }
      lambda = shorter;
      nlp->y = start_y;
      nlp->multipliers = start_multipliers;
      nlp->warm = start_warm;
    }
    const bool landed_on_request = is_requested && lambda == requested[next_requested];
    if (landed_on_request) {
      ++next_requested;
      if (lambda == grid) grid *= settings.grid_ratio;
    } else if (lambda == grid) {
      grid *= settings.grid_ratio;
    }
    nlp->warm = true;
    ++branch.steps;
    branch.jumps += jumped ? 1 : 0;
    mixed.expected_utilities(p, u);
    QrePoint point = qre_point(mixed, p, u, lambda, landed_on_request);
    if (point.residual > kPolishAbove) {
      // Ipopt's conditions in log-probabilities carry a factor p in every row, so they
      // also hold where a probability has collapsed towards 0: Newton on the logit
      // equations from Ipopt's answer finds the equilibrium of its basin.
      if (!polish_qre(mixed, lambda, p, watch)) {
        return recorder.finish(StopReason::path_lost, "Ipopt's answer at lambda " + std::to_string(lambda) +
                                                          " is no logit equilibrium, and Newton from it failed");
      }
      ++branch.polished;
      mixed.expected_utilities(p, u);
      point = qre_point(mixed, p, u, lambda, landed_on_request);
      for (std::size_t k = 0; k < p.size(); ++k) nlp->y[k] = std::log(std::max(p[k], 1e-300));
    }
    previous = lambda;
    previous_p = p;
    recorder.record(std::move(point));
    const QrePoint& here = branch.points.back();
    if (lambda >= last_target && here.regret <= settings.end_regret * range) {
      branch.ended = true;
      return recorder.finish(StopReason::none, "");
    }
    if (lambda >= settings.max_lambda) {
      return recorder.finish(
          StopReason::lambda_limit,
          "lambda reached max-lambda " + std::to_string(settings.max_lambda) + " before the end regret");
    }
  }
}

}  // namespace platoon
