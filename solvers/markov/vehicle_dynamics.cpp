#include "solvers/markov/vehicle_dynamics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>

#include "model/errors.hpp"
#include "model/evaluation.hpp"
#include "model/game_state.hpp"
#include "solvers/markov/sparse_lu.hpp"
#include "solvers/report_format.hpp"

namespace platoon {
namespace {

/// The vehicle game's rule, answering from one GameState moved to each profile asked
/// (breadth-first neighbours differ in few slots, so the moves are cheap).
class VehicleRevision : public RevisionProcess {
 public:
  VehicleRevision(const Game& game, RevisionRule rule)
      : game_(game), state_(game, game.preferred_profile()), rule_(rule) {}
  int width() const override { return game_.vehicle_count(); }
  void steps(std::span<const int> from, StepList& out) override {
    const int n = game_.vehicle_count();
    for (int i = 0; i < n; ++i) {
      if (state_.slot_of(i) != from[static_cast<std::size_t>(i)]) state_.move(i, from[static_cast<std::size_t>(i)]);
    }
    if (rule_ == RevisionRule::best) {
      for (int i = 0; i < n; ++i) {
        const int to = state_.best_response(i, Objective::utility).slot;
        if (to != from[static_cast<std::size_t>(i)]) out.add_move(from, i, to, 1.0 / n);
      }
      return;
    }
    improving_.clear();
    for (int i = 0; i < n; ++i) {
      const double now = state_.utility(i);
      for (int a = game_.first_slot(i); a <= game_.last_slot(i); ++a) {
        if (a != state_.slot_of(i) && state_.value(i, a, Objective::utility) - now > kTolerance) {
          improving_.emplace_back(i, a);
        }
      }
    }
    for (const auto& [i, a] : improving_) out.add_move(from, i, a, 1.0 / static_cast<double>(improving_.size()));
  }

 private:
  const Game& game_;
  GameState state_;
  RevisionRule rule_;
  std::vector<std::pair<int, int>> improving_;
};

/// What a factorisation may use: the memory limit less what the process already holds.
std::size_t factorisation_budget(const StopWatch& watch) {
  const std::size_t limit = watch.limits().memory_bytes;
  const std::size_t used = resident_bytes();
  return used < limit ? limit - used : 0;
}

}  // namespace

std::string to_string(RevisionRule rule) { return rule == RevisionRule::best ? "best" : "better"; }

std::unique_ptr<RevisionProcess> revision_process(const Game& game, RevisionRule rule) {
  return std::make_unique<VehicleRevision>(game, rule);
}

const EndPoint* EndDistribution::most_likely() const {
  const EndPoint* best = nullptr;
  for (const EndPoint& e : ends) {
    if (best == nullptr || e.probability > best->probability) best = &e;
  }
  return best;
}

EndDistribution end_distribution(const Game& game, const Profile& start, RevisionRule rule, std::int64_t max_states,
                                 std::optional<double> potential_max, StopWatch& watch) {
  const std::unique_ptr<RevisionProcess> process = revision_process(game, rule);
  return end_distribution(game, *process, start, rule, max_states, potential_max, watch);
}

EndDistribution end_distribution(const Game& game, RevisionProcess& process, const Profile& start, RevisionRule rule,
                                 std::int64_t max_states, std::optional<double> potential_max, StopWatch& watch) {
  EndDistribution out;
  out.rule = rule;
  out.start = start;
  const RevisionChain chain = explore(process, start, max_states, watch);
  // Cut short, the chain has stored more profiles than it has expanded: count them all.
  out.reachable = chain.stored();
  out.complete = chain.complete;
  out.stop = chain.stop;
  if (!chain.complete) {
    out.message =
        chain.stop == StopReason::size_cap
            ? "more than " + std::to_string(max_states) + " profiles are reachable from the start (max-states)"
            : watch.message() + " after " + std::to_string(chain.states()) + " reachable profiles";
    return out;
  }
  // The absorption copies the steps into a graph and keeps a few arrays per profile.
  const std::size_t absorb_bytes = chain.target.size() * 24 + static_cast<std::size_t>(chain.states()) * 64;
  if (watch.would_exceed_memory(absorb_bytes)) {
    out.complete = false;
    out.stop = StopReason::memory_limit;
    out.message = "the absorption of " + std::to_string(chain.states()) + " profiles would pass the memory limit";
    return out;
  }
  const Absorption absorption = absorb(chain);
  out.components = absorption.components;
  out.largest_component = absorption.largest_component;
  out.expected_moves = absorption.expected_moves;
  out.expected_revisions = absorption.expected_steps;
  double at_maximum = 0;
  for (const SinkComponent& sink : absorption.sinks) {
    if (sink.states.size() == 1) {
      EndPoint end;
      end.profile = chain.profile_copy(sink.states[0]);
      const Evaluation e = evaluate(game, end.profile);
      end.probability = sink.probability;
      end.welfare = e.welfare;
      end.potential = e.potential;
      out.expected_welfare += end.probability * end.welfare;
      out.expected_potential += end.probability * end.potential;
      if (potential_max && end.potential >= *potential_max - kTolerance) at_maximum += end.probability;
      out.ends.push_back(std::move(end));
      continue;
    }
    CyclingSink cycle;
    cycle.probability = sink.probability;
    cycle.stationary = sink.stationary;
    for (std::size_t k = 0; k < sink.states.size(); ++k) {
      cycle.profiles.push_back(chain.profile_copy(sink.states[k]));
      const Evaluation e = evaluate(game, cycle.profiles.back());
      cycle.welfare += sink.stationary[k] * e.welfare;
      cycle.potential += sink.stationary[k] * e.potential;
    }
    out.expected_welfare += cycle.probability * cycle.welfare;
    out.expected_potential += cycle.probability * cycle.potential;
    out.cycles.push_back(std::move(cycle));
  }
  if (potential_max) {
    out.potential_max = potential_max;
    out.potential_max_probability = at_maximum;
  }
  return out;
}

std::optional<std::int64_t> profile_count(const Game& game, std::int64_t max_profiles) {
  std::int64_t count = 1;
  for (int i = 0; i < game.vehicle_count(); ++i) {
    count *= game.action_count(i);
    if (count > max_profiles) return std::nullopt;
  }
  return count;
}

Profile LogitDynamics::profile(std::int64_t k) const {
  Profile p(first_slots.size());
  for (std::size_t i = 0; i < p.size(); ++i) {
    p[i] = first_slots[i] + static_cast<int>(k % action_counts[i]);
    k /= action_counts[i];
  }
  return p;
}

namespace {

/// A symmetric positive definite matrix: its diagonal and its off-diagonal rows.
struct SymmetricRows {
  std::vector<std::int64_t> start;
  std::vector<std::int32_t> column;
  std::vector<double> value, diagonal;
  void multiply(const std::vector<double>& x, std::vector<double>& y) const {
    for (std::size_t r = 0; r < diagonal.size(); ++r) {
      double acc = diagonal[r] * x[r];
      for (auto e = start[r]; e < start[r + 1]; ++e) {
        acc += value[static_cast<std::size_t>(e)] * x[static_cast<std::size_t>(column[static_cast<std::size_t>(e)])];
      }
      y[r] = acc;
    }
  }
};

struct ConjugateGradients {
  std::vector<double> x;
  std::int64_t iterations = 0;
  double residual = 1;  ///< |b - A x| / |b|
  /// The preconditioned operator's condition number as the Lanczos tridiagonal of the
  /// steps sees it (its extreme Ritz values; from below, but close once they converge).
  double condition = 1;
};

/// Eigenvalues of a symmetric tridiagonal matrix below x (Sturm sequence count).
std::size_t eigenvalues_below(const std::vector<double>& diagonal, const std::vector<double>& off, double x) {
  std::size_t count = 0;
  double d = 1;
  for (std::size_t k = 0; k < diagonal.size(); ++k) {
    const double o = k == 0 ? 0 : off[k - 1];
    d = diagonal[k] - x - (k == 0 ? 0 : o * o / d);
    if (d == 0) d = 1e-300;
    if (d < 0) ++count;
  }
  return count;
}

/// The largest over the smallest eigenvalue of the tridiagonal, by bisection.
double tridiagonal_condition(const std::vector<double>& diagonal, const std::vector<double>& off) {
  if (diagonal.empty()) return 1;
  double lo = 0, hi = 0;
  for (std::size_t k = 0; k < diagonal.size(); ++k) {  // Gershgorin
    const double radius = (k > 0 ? std::abs(off[k - 1]) : 0) + (k < off.size() ? std::abs(off[k]) : 0);
    hi = std::max(hi, diagonal[k] + radius);
  }
  auto bisect = [&](std::size_t index) {  // the index-th smallest eigenvalue (0-based)
    double a = lo, b = hi;
    for (int step = 0; step < 200 && b - a > 1e-17 * b; ++step) {
      const double mid = 0.5 * (a + b);
      if (eigenvalues_below(diagonal, off, mid) > index) {
        b = mid;
      } else {
        a = mid;
      }
    }
    return 0.5 * (a + b);
  };
  const double smallest = bisect(0), largest = bisect(diagonal.size() - 1);
  return smallest > 0 ? largest / smallest : std::numeric_limits<double>::infinity();
}

/// Conjugate gradients with the diagonal as preconditioner, from x = 0, until the relative
/// residual reaches kConjugateGradientTolerance, kMaxConjugateGradientSteps pass or the
/// watch says stop.
ConjugateGradients conjugate_gradients(const SymmetricRows& a, const std::vector<double>& b, StopWatch& watch) {
  const std::size_t m = b.size();
  ConjugateGradients out;
  out.x.assign(m, 0.0);
  std::vector<double> res = b, z(m), dir(m), a_dir(m);
  double b_norm = 0, rz = 0;
  for (std::size_t r = 0; r < m; ++r) {
    b_norm += b[r] * b[r];
    dir[r] = z[r] = res[r] / a.diagonal[r];
    rz += res[r] * z[r];
  }
  b_norm = std::sqrt(b_norm);
  if (b_norm == 0) {
    out.residual = 0;
    return out;
  }
  std::vector<double> lanczos_diagonal, lanczos_off;
  double previous_step = 0, previous_ratio = 0;
  while (out.iterations < kMaxConjugateGradientSteps) {
    if ((out.iterations & 15) == 0 && watch.should_stop()) break;
    ++out.iterations;
    a.multiply(dir, a_dir);
    double curvature = 0;
    for (std::size_t r = 0; r < m; ++r) curvature += dir[r] * a_dir[r];
    const double step = rz / curvature;
    lanczos_diagonal.push_back(1 / step + (previous_step > 0 ? previous_ratio / previous_step : 0));
    if (previous_step > 0) lanczos_off.push_back(std::sqrt(previous_ratio) / previous_step);
    previous_step = step;
    double norm = 0;
    for (std::size_t r = 0; r < m; ++r) {
      out.x[r] += step * dir[r];
      res[r] -= step * a_dir[r];
      norm += res[r] * res[r];
    }
    out.residual = std::sqrt(norm) / b_norm;
    if (out.residual <= kConjugateGradientTolerance) break;
    double rz_next = 0;
    for (std::size_t r = 0; r < m; ++r) {
      z[r] = res[r] / a.diagonal[r];
      rz_next += res[r] * z[r];
    }
    const double ratio = rz_next / rz;
    previous_ratio = ratio;
    rz = rz_next;
    for (std::size_t r = 0; r < m; ++r) dir[r] = z[r] + ratio * dir[r];
  }
  out.condition = tridiagonal_condition(lanczos_diagonal, lanczos_off);
  return out;
}

/// The logit-response chain over every profile: the utilities tabulated once, then at each
/// beta the log choice probabilities and one of two solution methods.
class LogitChain {
 public:
  LogitChain(const Game& game, LogitDynamics& out, std::size_t reduction_states, StopWatch& watch)
      : game_(game), out_(out), watch_(watch), reduction_states_(reduction_states) {}

  /// Tabulates u_i(a, s_-i), W and Phi of every profile; false when the watch stopped it.
  bool tabulate();
  /// Solves at one beta by `method` into `point`.
  void solve(double beta, LogitMethod method, bool keep_stationary, LogitPoint& point);

 private:
  std::size_t profiles() const { return static_cast<std::size_t>(out_.profiles); }
  /// Profile number of k with vehicle i's slot index (within its window) set to `digit`.
  std::size_t neighbour(std::size_t k, int i, int digit) const {
    const auto st = stride_[static_cast<std::size_t>(i)];
    const auto own = static_cast<std::int64_t>((static_cast<std::int64_t>(k) / st) % action_count(i));
    return static_cast<std::size_t>(static_cast<std::int64_t>(k) + (digit - own) * st);
  }
  int digit(std::size_t k, int i) const {
    return static_cast<int>((static_cast<std::int64_t>(k) / stride_[static_cast<std::size_t>(i)]) % action_count(i));
  }
  int action_count(int i) const { return out_.action_counts[static_cast<std::size_t>(i)]; }
  /// log P(k -> neighbour(k, i, a)) = log q_i(a | k) - log N, for every k, i, a.
  void log_choices(double beta);
  double log_step(std::size_t k, int i, int a) const {
    return log_choice_[k * actions_ + offset_[static_cast<std::size_t>(i)] + static_cast<std::size_t>(a)];
  }
  /// Calls fn(i, a, own, to) for every step out of profile k: vehicle i from its slot
  /// index `own` to `a`, reaching profile `to`.
  template <class Fn>
  void for_each_step(std::size_t k, Fn&& fn) const {
    for (int i = 0; i < n_; ++i) {
      const int own = digit(k, i);
      for (int a = 0; a < action_count(i); ++a) {
        if (a != own) fn(i, a, own, neighbour(k, i, a));
      }
    }
  }
  void solve_lu(double beta, LogitPoint& point, std::vector<double>& pi);
  void solve_reversible(LogitPoint& point, std::vector<double>& pi);
  /// The expected steps from the start to a maximiser by state reduction (dense).
  double reduced_hitting_time(const std::vector<std::size_t>& member, const std::vector<std::int64_t>& index) const;
  void figures(double beta, const std::vector<double>& pi, LogitPoint& point) const;

  const Game& game_;
  LogitDynamics& out_;
  StopWatch& watch_;
  std::size_t reduction_states_;
  int n_ = 0;
  std::vector<std::int64_t> stride_;
  std::vector<std::size_t> offset_;
  std::size_t actions_ = 0;
  std::size_t start_ = 0;
  std::vector<double> utility_, welfare_, potential_, log_choice_;
  std::vector<char> target_;
};

bool LogitChain::tabulate() {
  const Profile& start = out_.start;
  n_ = game_.vehicle_count();
  stride_.assign(static_cast<std::size_t>(n_), 1);
  offset_.assign(static_cast<std::size_t>(n_) + 1, 0);
  for (int i = 0; i < n_; ++i) {
    const auto u = static_cast<std::size_t>(i);
    out_.first_slots.push_back(game_.first_slot(i));
    out_.action_counts.push_back(game_.action_count(i));
    if (i > 0) stride_[u] = stride_[u - 1] * game_.action_count(i - 1);
    offset_[u + 1] = offset_[u] + static_cast<std::size_t>(game_.action_count(i));
    start_ += static_cast<std::size_t>((start[u] - game_.first_slot(i)) * stride_[u]);
  }
  actions_ = offset_.back();
  // The utilities, the log choice probabilities and the sparse matrices built from them.
  const std::size_t table_bytes = profiles() * (3 * actions_ + 4) * sizeof(double);
  if (table_bytes > factorisation_budget(watch_)) {
    throw SparseTooLarge("the tables of " + std::to_string(profiles()) + " profiles need " +
                         std::to_string(table_bytes >> 20) + " MiB, above the memory limit");
  }
  utility_.resize(profiles() * actions_);
  welfare_.resize(profiles());
  potential_.resize(profiles());
  Profile p = out_.profile(0);
  GameState state(game_, p);
  for (std::size_t k = 0; k < profiles(); ++k) {
    if ((k & 1023) == 0 && watch_.should_stop()) {
      out_.stop = watch_.reason();
      out_.message = watch_.message() + " while tabulating the utilities";
      return false;
    }
    for (int i = 0; i < n_; ++i) {
      if (state.slot_of(i) != p[static_cast<std::size_t>(i)]) state.move(i, p[static_cast<std::size_t>(i)]);
    }
    double* row = utility_.data() + k * actions_;
    for (int i = 0; i < n_; ++i) {
      for (int a = game_.first_slot(i); a <= game_.last_slot(i); ++a) {
        row[offset_[static_cast<std::size_t>(i)] + static_cast<std::size_t>(a - game_.first_slot(i))] =
            state.value(i, a, Objective::utility);
      }
    }
    const Evaluation e = evaluate(game_, p);
    welfare_[k] = e.welfare;
    potential_[k] = e.potential;
    for (int i = 0; i < n_; ++i) {  // the next profile number: vehicle 0 fastest
      if (++p[static_cast<std::size_t>(i)] <= game_.last_slot(i)) break;
      p[static_cast<std::size_t>(i)] = game_.first_slot(i);
    }
  }
  out_.potential_max = *std::max_element(potential_.begin(), potential_.end());
  target_.assign(profiles(), 0);
  for (std::size_t k = 0; k < profiles(); ++k) {
    if (potential_[k] >= out_.potential_max - kTolerance) {
      target_[k] = 1;
      out_.maximisers.push_back(static_cast<std::int64_t>(k));
    }
  }
  std::int64_t steps = 0;
  for (int i = 0; i < n_; ++i) steps += game_.action_count(i) - 1;
  out_.transitions = static_cast<std::int64_t>(profiles()) * (steps + 1);
  return true;
}

void LogitChain::log_choices(double beta) {
  log_choice_.resize(profiles() * actions_);
  const double log_n = std::log(static_cast<double>(n_));
  for (std::size_t k = 0; k < profiles(); ++k) {
    const double* u = utility_.data() + k * actions_;
    double* out = log_choice_.data() + k * actions_;
    for (int i = 0; i < n_; ++i) {
      const std::size_t lo = offset_[static_cast<std::size_t>(i)], hi = offset_[static_cast<std::size_t>(i) + 1];
      const double top = *std::max_element(u + lo, u + hi);
      double sum = 0;
      for (std::size_t a = lo; a < hi; ++a) sum += std::exp(beta * (u[a] - top));
      const double log_sum = std::log(sum) + log_n;
      for (std::size_t a = lo; a < hi; ++a) out[a] = beta * (u[a] - top) - log_sum;
    }
  }
}

void LogitChain::figures(double beta, const std::vector<double>& pi, LogitPoint& point) const {
  const double top = out_.potential_max;
  double z = 0;
  for (std::size_t k = 0; k < profiles(); ++k) z += std::exp(beta * (potential_[k] - top));
  for (std::size_t k = 0; k < profiles(); ++k) {
    point.expected_welfare += pi[k] * welfare_[k];
    point.expected_potential += pi[k] * potential_[k];
    if (target_[k]) point.maximiser_probability += pi[k];
    point.closed_form_gap =
        std::max(point.closed_form_gap, std::abs(pi[k] - std::exp(beta * (potential_[k] - top)) / z));
  }
}

void LogitChain::solve_lu(double beta, LogitPoint& point, std::vector<double>& pi) {
  std::vector<std::int64_t> hitting_index(profiles(), -1);
  std::int64_t transient = 0;
  for (std::size_t k = 0; k < profiles(); ++k) {
    if (!target_[k]) hitting_index[k] = transient++;
  }
  SparseMatrix stationary_system(static_cast<std::int64_t>(profiles()));
  SparseMatrix hitting_system(transient);
  for (std::size_t k = 0; k < profiles(); ++k) {
    // The diagonal of I - P as the sum of the ways out, not 1 - P(stay): at large beta
    // staying has probability 1 - 1e-17, and the difference would be lost.
    double out = 0;
    for_each_step(k, [&](int i, int a, int, std::size_t to) {
      const double q = std::exp(log_step(k, i, a));
      out += q;
      // (I - P)^T with row 0 the normalisation; (I - P) on the non-maximisers.
      if (to != 0) stationary_system.add(static_cast<std::int64_t>(to), static_cast<std::int64_t>(k), -q);
      if (!target_[k] && !target_[to]) hitting_system.add(hitting_index[k], hitting_index[to], -q);
    });
    stationary_system.add(0, static_cast<std::int64_t>(k), 1.0);
    if (k != 0) stationary_system.add(static_cast<std::int64_t>(k), static_cast<std::int64_t>(k), out);
    if (!target_[k]) hitting_system.add(hitting_index[k], hitting_index[k], out);
  }
  std::vector<double> b(profiles(), 0.0);
  b[0] = 1;
  try {
    pi = stationary_system.solve(b, factorisation_budget(watch_), &point.stationary_rcond);
  } catch (const SparseTooLarge&) {
    throw;
  } catch (const std::runtime_error& e) {
    throw InvalidInput("beta", "at beta " + format_number(beta) + " the chain cannot be solved (" + e.what() +
                                   "): its smallest choice probabilities underflow; use a smaller beta");
  }
  for (const double x : pi) point.stationary_accurate = point.stationary_accurate && x >= -1e-12;
  point.stationary_accurate = point.stationary_accurate && point.stationary_rcond >= kMinRcond;
  if (!target_[start_]) {
    const std::vector<double> h = hitting_system.solve(std::vector<double>(static_cast<std::size_t>(transient), 1.0),
                                                       factorisation_budget(watch_), &point.hitting_rcond);
    point.hitting_time = h[static_cast<std::size_t>(hitting_index[start_])];
    point.hitting_solver = HittingSolver::lu;
    point.hitting_accurate = point.hitting_rcond >= kMinRcond && point.hitting_time >= 1;
  }
}

void LogitChain::solve_reversible(LogitPoint& point, std::vector<double>& pi) {
  // log pi along the spanning tree k -> k with its lowest non-zero digit set to 0 (a
  // smaller number): pi(k) / pi(parent) = P(parent -> k) / P(k -> parent).
  std::vector<double> log_pi(profiles(), 0.0);
  for (std::size_t k = 1; k < profiles(); ++k) {
    int i = 0;
    while (digit(k, i) == 0) ++i;
    const std::size_t parent = neighbour(k, i, 0);
    log_pi[k] = log_pi[parent] + log_step(parent, i, digit(k, i)) - log_step(k, i, 0);
  }
  // Detailed balance on every edge certifies pi stationary; a chain without it has no
  // such pi (Kolmogorov's criterion) and is refused.
  double worst = 0;
  for (std::size_t k = 0; k < profiles(); ++k) {
    for_each_step(k, [&](int i, int a, int own, std::size_t to) {
      if (a > own) worst = std::max(worst, std::abs(log_pi[k] + log_step(k, i, a) - log_pi[to] - log_step(to, i, own)));
    });
  }
  point.balance_gap = worst;
  point.stationary_accurate = worst <= 1e-8;
  const double top = *std::max_element(log_pi.begin(), log_pi.end());
  double partition = 0;
  for (const double x : log_pi) partition += std::exp(x - top);
  pi.resize(profiles());
  for (std::size_t k = 0; k < profiles(); ++k) pi[k] = std::exp(log_pi[k] - top) / partition;
  if (target_[start_] || !point.stationary_accurate) {
    point.hitting_accurate = target_[start_] != 0;
    return;
  }
  std::vector<std::int64_t> index(profiles(), -1);
  std::vector<std::size_t> member;
  for (std::size_t k = 0; k < profiles(); ++k) {
    if (!target_[k]) {
      index[k] = static_cast<std::int64_t>(member.size());
      member.push_back(k);
    }
  }
  const std::size_t m = member.size();
  if (m <= reduction_states_) {
    point.hitting_solver = HittingSolver::reduction;
    point.hitting_time = reduced_hitting_time(member, index);
    point.hitting_accurate = point.hitting_time >= 1;
    return;
  }
  // (I - Q) h = 1 off the maximisers, symmetrised by reversibility: S = D^1/2 (I - Q)
  // D^-1/2 has off-diagonal -sqrt(P(k->k') P(k'->k)); conjugate gradients with the
  // diagonal as preconditioner, on y = D^1/2 h.
  point.hitting_solver = HittingSolver::conjugate_gradients;
  SymmetricRows rows;
  rows.start.assign(m + 1, 0);
  rows.diagonal.resize(m);
  const std::size_t off_diagonal = m * (actions_ - static_cast<std::size_t>(n_));  // at most; no regrowth
  rows.column.reserve(off_diagonal);
  rows.value.reserve(off_diagonal);
  for (std::size_t r = 0; r < m; ++r) {
    const std::size_t k = member[r];
    double out = 0;
    for_each_step(k, [&](int i, int a, int own, std::size_t to) {
      out += std::exp(log_step(k, i, a));
      if (target_[to]) return;
      rows.column.push_back(static_cast<std::int32_t>(index[to]));
      rows.value.push_back(-std::exp(0.5 * (log_step(k, i, a) + log_step(to, i, own))));
    });
    rows.diagonal[r] = out;
    rows.start[r + 1] = static_cast<std::int64_t>(rows.column.size());
  }
  std::vector<double> b(m);
  for (std::size_t r = 0; r < m; ++r) b[r] = std::exp(0.5 * (log_pi[member[r]] - top));
  const ConjugateGradients cg = conjugate_gradients(rows, b, watch_);
  const std::vector<double>& x = cg.x;
  point.iterations = cg.iterations;
  point.hitting_residual = cg.residual;
  const auto r0 = static_cast<std::size_t>(index[start_]);
  point.hitting_time = x[r0] / std::exp(0.5 * (log_pi[start_] - top));
  // |error| / |y| <= condition x residual, and the start's entry of y = D^1/2 h may be a
  // small part of |y|: its own relative error is at most that much larger.
  double y_norm = 0;
  for (const double v : x) y_norm += v * v;
  point.hitting_error = cg.condition * cg.residual * std::sqrt(y_norm) / std::abs(x[r0]);
  point.hitting_accurate =
      cg.residual <= kConjugateGradientTolerance && point.hitting_error <= kMaxHittingError && point.hitting_time >= 1;
}

double LogitChain::reduced_hitting_time(const std::vector<std::size_t>& member,
                                        const std::vector<std::int64_t>& index) const {
  // h(x) = (tau(x) + sum_y R(x, y) h(y)) / leave(x) over the non-maximisers, R the
  // one-step probabilities between them, leave(x) the sum of x's ways out; eliminating z
  // folds its row into each row that leads to it. leave(x) is always recomputed as the
  // sum of what remains (Grassmann, Taksar and Heyman): no subtraction, so every figure
  // keeps its relative accuracy, however rare the ways out.
  const std::size_t m = member.size();
  std::vector<double> rate(m * m, 0.0), exit(m, 0.0), tau(m, 1.0);
  for (std::size_t r = 0; r < m; ++r) {
    const std::size_t k = member[r];
    for_each_step(k, [&](int i, int a, int, std::size_t to) {
      const double q = std::exp(log_step(k, i, a));
      if (target_[to]) {
        exit[r] += q;
      } else {
        rate[r * m + static_cast<std::size_t>(index[to])] += q;
      }
    });
  }
  const auto start = static_cast<std::size_t>(index[start_]);
  std::vector<char> alive(m, 1);
  for (std::size_t z = m; z-- > 0;) {
    if (z == start) continue;
    double out = exit[z];
    for (std::size_t y = 0; y < m; ++y) {
      if (alive[y] && y != z) out += rate[z * m + y];
    }
    alive[z] = 0;
    const double* row_z = rate.data() + z * m;
    for (std::size_t x = 0; x < m; ++x) {
      double& into = rate[x * m + z];
      if (!alive[x] || into == 0) continue;
      const double f = into / out;
      into = 0;
      tau[x] += f * tau[z];
      exit[x] += f * exit[z];
      double* row_x = rate.data() + x * m;
      for (std::size_t y = 0; y < m; ++y) {
        if (alive[y] && y != x) row_x[y] += f * row_z[y];
      }
    }
  }
  return tau[start] / exit[start];
}

void LogitChain::solve(double beta, LogitMethod method, bool keep_stationary, LogitPoint& point) {
  point.beta = beta;
  log_choices(beta);
  std::vector<double> pi;
  point.method = method == LogitMethod::lu ? LogitMethod::lu : LogitMethod::reversible;
  if (point.method == LogitMethod::reversible) solve_reversible(point, pi);
  if (method == LogitMethod::lu || (method == LogitMethod::automatic && !point.stationary_accurate)) {
    // Not reversible (never so for the vehicle game, whose potential makes it so): the LU
    // needs nothing of the chain.
    point = LogitPoint{};
    point.beta = beta;
    point.method = LogitMethod::lu;
    solve_lu(beta, point, pi);
  }
  figures(beta, pi, point);
  if (keep_stationary) point.stationary = std::move(pi);
}

}  // namespace

std::string to_string(HittingSolver solver) {
  switch (solver) {
    case HittingSolver::none:
      return "none";
    case HittingSolver::lu:
      return "lu";
    case HittingSolver::reduction:
      return "state-reduction";
    case HittingSolver::conjugate_gradients:
      return "conjugate-gradients";
  }
  return "none";
}

std::string to_string(LogitMethod method) {
  switch (method) {
    case LogitMethod::automatic:
      return "auto";
    case LogitMethod::lu:
      return "lu";
    case LogitMethod::reversible:
      return "reversible";
  }
  return "auto";
}

LogitDynamics logit_dynamics(const Game& game, const Profile& start, const std::vector<double>& betas,
                             const LogitSettings& settings, StopWatch& watch) {
  LogitDynamics out;
  out.start = start;
  const std::optional<std::int64_t> count = profile_count(game, settings.max_profiles);
  if (!count) {
    out.stop = StopReason::size_cap;
    double all = 1;
    for (int i = 0; i < game.vehicle_count(); ++i) all *= game.action_count(i);
    out.message = "the logit-response chain has one state per profile, and this game has " + format_number(all) +
                  ", more than " + std::to_string(settings.max_profiles) + " (max-profiles)";
    return out;
  }
  out.profiles = *count;
  try {
    LogitChain chain(game, out, settings.reduction_states, watch);
    if (!chain.tabulate()) return out;
    for (const double beta : betas) {
      LogitPoint point;
      chain.solve(beta, settings.method, settings.keep_stationary, point);
      out.points.push_back(std::move(point));
      if (watch.should_stop() && out.points.size() < betas.size()) {
        out.stop = watch.reason();
        out.message = watch.message() + " after " + std::to_string(out.points.size()) + " of " +
                      std::to_string(betas.size()) + " betas";
        break;
      }
    }
  } catch (const SparseTooLarge& e) {
    out.stop = StopReason::memory_limit;
    out.message = std::string(e.what()) + " (method reversible needs no factorisation)";
  }
  return out;
}

}  // namespace platoon
