#include "solvers/markov/vehicle_dynamics.hpp"

#include <algorithm>
#include <cmath>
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
  EndDistribution out;
  out.rule = rule;
  out.start = start;
  const std::unique_ptr<RevisionProcess> process = revision_process(game, rule);
  const RevisionChain chain = explore(*process, start, max_states, watch);
  // Cut short, the chain has stored more profiles than it has expanded: count them all.
  out.reachable = static_cast<std::int64_t>(chain.slots.size() / static_cast<std::size_t>(std::max(1, chain.width)));
  out.complete = chain.complete;
  out.stop = chain.stop;
  if (!chain.complete) {
    out.message =
        chain.stop == StopReason::size_cap
            ? "more than " + std::to_string(max_states) + " profiles are reachable from the start (max-states)"
            : watch.message() + " after " + std::to_string(chain.states()) + " reachable profiles";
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
    for (std::size_t k = 0; k < sink.states.size(); ++k) {
      const Evaluation e = evaluate(game, chain.profile_copy(sink.states[k]));
      out.expected_welfare += sink.probability * sink.stationary[k] * e.welfare;
      out.expected_potential += sink.probability * sink.stationary[k] * e.potential;
    }
    out.cycles.push_back(sink);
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

void solve_logit(const Game& game, const std::vector<double>& betas, bool keep_stationary, StopWatch& watch,
                 LogitDynamics& out) {
  const Profile& start = out.start;
  const int n = game.vehicle_count();
  std::vector<std::int64_t> stride(static_cast<std::size_t>(n));
  std::vector<std::size_t> offset(static_cast<std::size_t>(n) + 1, 0);
  std::int64_t start_number = 0;
  for (int i = 0; i < n; ++i) {
    out.first_slots.push_back(game.first_slot(i));
    out.action_counts.push_back(game.action_count(i));
    stride[static_cast<std::size_t>(i)] =
        i == 0 ? 1 : stride[static_cast<std::size_t>(i) - 1] * game.action_count(i - 1);
    offset[static_cast<std::size_t>(i) + 1] =
        offset[static_cast<std::size_t>(i)] + static_cast<std::size_t>(game.action_count(i));
    start_number += (start[static_cast<std::size_t>(i)] - game.first_slot(i)) * stride[static_cast<std::size_t>(i)];
  }
  const std::size_t actions = offset.back();
  const auto profiles = static_cast<std::size_t>(out.profiles);
  const std::size_t table_bytes = profiles * (actions + 2) * sizeof(double);
  if (table_bytes > factorisation_budget(watch)) {
    throw SparseTooLarge("the utility table of " + std::to_string(profiles) + " profiles needs " +
                         std::to_string(table_bytes >> 20) + " MiB, above the memory limit");
  }
  // u_i(a, s_-i) for every profile, vehicle and slot, then W and Phi of every profile.
  std::vector<double> utility(profiles * actions), welfare(profiles), potential(profiles);
  Profile p = out.profile(0);
  GameState state(game, p);
  for (std::size_t k = 0; k < profiles; ++k) {
    if ((k & 1023) == 0 && watch.should_stop()) {
      out.stop = watch.reason();
      out.message = watch.message() + " while tabulating the utilities";
      return;
    }
    for (int i = 0; i < n; ++i) {
      if (state.slot_of(i) != p[static_cast<std::size_t>(i)]) state.move(i, p[static_cast<std::size_t>(i)]);
    }
    double* row = utility.data() + k * actions;
    for (int i = 0; i < n; ++i) {
      for (int a = game.first_slot(i); a <= game.last_slot(i); ++a) {
        row[offset[static_cast<std::size_t>(i)] + static_cast<std::size_t>(a - game.first_slot(i))] =
            state.value(i, a, Objective::utility);
      }
    }
    const Evaluation e = evaluate(game, p);
    welfare[k] = e.welfare;
    potential[k] = e.potential;
    for (int i = 0; i < n; ++i) {  // the next profile number: vehicle 0 fastest
      if (++p[static_cast<std::size_t>(i)] <= game.last_slot(i)) break;
      p[static_cast<std::size_t>(i)] = game.first_slot(i);
    }
  }
  out.potential_max = *std::max_element(potential.begin(), potential.end());
  std::vector<char> target(profiles, 0);
  for (std::size_t k = 0; k < profiles; ++k) {
    if (potential[k] >= out.potential_max - kTolerance) {
      target[k] = 1;
      out.maximisers.push_back(static_cast<std::int64_t>(k));
    }
  }
  std::vector<std::int64_t> hitting_index(profiles, -1);
  std::int64_t transient = 0;
  for (std::size_t k = 0; k < profiles; ++k) {
    if (!target[k]) hitting_index[k] = transient++;
  }

  std::vector<double> choice(actions);  // one profile's choice probabilities
  for (const double beta : betas) {
    LogitPoint point;
    point.beta = beta;
    SparseMatrix stationary_system(static_cast<std::int64_t>(profiles));
    SparseMatrix hitting_system(transient);
    std::int64_t nonzeros = 0;
    for (std::size_t k = 0; k < profiles; ++k) {
      const double* u = utility.data() + k * actions;
      Profile digits = out.profile(static_cast<std::int64_t>(k));
      // The diagonal of I - P as the sum of the ways out, not 1 - P(stay): at large beta
      // staying has probability 1 - 1e-17, and the difference would be lost.
      double leave = 0;
      for (int i = 0; i < n; ++i) {
        const std::size_t lo = offset[static_cast<std::size_t>(i)], hi = offset[static_cast<std::size_t>(i) + 1];
        const double top = *std::max_element(u + lo, u + hi);
        double sum = 0;
        for (std::size_t a = lo; a < hi; ++a) sum += choice[a] = std::exp(beta * (u[a] - top));
        const int own = digits[static_cast<std::size_t>(i)] - game.first_slot(i);
        for (std::size_t a = lo; a < hi; ++a) {
          const double q = choice[a] / sum / n;
          const auto move = static_cast<std::int64_t>(a - lo) - own;
          if (move == 0) continue;
          leave += q;
          const auto to =
              static_cast<std::size_t>(static_cast<std::int64_t>(k) + move * stride[static_cast<std::size_t>(i)]);
          ++nonzeros;
          // (I - P)^T with row 0 the normalisation; (I - P) on the non-maximisers.
          if (to != 0) stationary_system.add(static_cast<std::int64_t>(to), static_cast<std::int64_t>(k), -q);
          if (!target[k] && !target[to]) hitting_system.add(hitting_index[k], hitting_index[to], -q);
        }
      }
      stationary_system.add(0, static_cast<std::int64_t>(k), 1.0);
      if (k != 0) stationary_system.add(static_cast<std::int64_t>(k), static_cast<std::int64_t>(k), leave);
      if (!target[k]) hitting_system.add(hitting_index[k], hitting_index[k], leave);
    }
    out.transitions = nonzeros + static_cast<std::int64_t>(profiles);
    std::vector<double> b(profiles, 0.0);
    b[0] = 1;
    std::vector<double> pi;
    try {
      pi = stationary_system.solve(b, factorisation_budget(watch), &point.stationary_rcond);
    } catch (const SparseTooLarge&) {
      throw;
    } catch (const std::runtime_error& e) {
      throw InvalidInput("beta", "at beta " + format_number(beta) + " the chain cannot be solved (" + e.what() +
                                     "): its smallest choice probabilities underflow; use a smaller beta");
    }
    const double z_top = out.potential_max;
    double z = 0;
    for (std::size_t k = 0; k < profiles; ++k) z += std::exp(beta * (potential[k] - z_top));
    for (std::size_t k = 0; k < profiles; ++k) {
      point.expected_welfare += pi[k] * welfare[k];
      point.expected_potential += pi[k] * potential[k];
      if (target[k]) point.maximiser_probability += pi[k];
      point.closed_form_gap =
          std::max(point.closed_form_gap, std::abs(pi[k] - std::exp(beta * (potential[k] - z_top)) / z));
      if (pi[k] < -1e-12) point.stationary_accurate = false;
    }
    point.stationary_accurate = point.stationary_accurate && point.stationary_rcond >= kMinRcond;
    if (!target[static_cast<std::size_t>(start_number)]) {
      const std::vector<double> h = hitting_system.solve(std::vector<double>(static_cast<std::size_t>(transient), 1.0),
                                                         factorisation_budget(watch), &point.hitting_rcond);
      point.hitting_time = h[static_cast<std::size_t>(hitting_index[static_cast<std::size_t>(start_number)])];
      point.hitting_accurate = point.hitting_rcond >= kMinRcond && point.hitting_time >= 1;
    }
    if (keep_stationary) point.stationary = std::move(pi);
    out.points.push_back(std::move(point));
    if (watch.should_stop() && out.points.size() < betas.size()) {
      out.stop = watch.reason();
      out.message = watch.message() + " after " + std::to_string(out.points.size()) + " of " +
                    std::to_string(betas.size()) + " betas";
      return;
    }
  }
}

}  // namespace

LogitDynamics logit_dynamics(const Game& game, const Profile& start, const std::vector<double>& betas,
                             std::int64_t max_profiles, bool keep_stationary, StopWatch& watch) {
  LogitDynamics out;
  out.start = start;
  const std::optional<std::int64_t> count = profile_count(game, max_profiles);
  if (!count) {
    out.stop = StopReason::size_cap;
    out.message = "the logit-response chain has one state per profile, and this game has more than " +
                  std::to_string(max_profiles) + " profiles (max-profiles)";
    return out;
  }
  out.profiles = *count;
  try {
    solve_logit(game, betas, keep_stationary, watch, out);
  } catch (const SparseTooLarge& e) {
    out.stop = StopReason::memory_limit;
    out.message = e.what();
  }
  return out;
}

}  // namespace platoon
