#include "solvers/logit/qre_points.hpp"

#include <algorithm>
#include <cmath>

#include "model/game_state.hpp"

namespace platoon {
namespace {

std::size_t slot_index(int k) { return static_cast<std::size_t>(k); }

/// Whether no player of `mixed` has a better reply to s (a profile of the whole game).
bool is_equilibrium(const MixedGame& mixed, const Profile& s) {
  const GameState state(mixed.game(), s);
  for (int i : mixed.vehicles()) {
    if (state.best_response(i, Objective::utility).slot != s[static_cast<std::size_t>(i)]) return false;
  }
  return true;
}

}  // namespace

QrePoint qre_point(const MixedGame& mixed, const std::vector<double>& p, const std::vector<double>& u, double lambda,
                   bool requested) {
  QrePoint out;
  out.lambda = lambda;
  out.p = p;
  out.requested = requested;
  const MixedFigures f = mixed.expected_figures(out.p);
  out.welfare = f.welfare;
  out.potential = f.potential;
  for (int i = 0; i < mixed.players(); ++i) {
    const int first = mixed.offset(i);
    const int k = mixed.action_count(i);
    double best = -1e300, mean = 0, top = -1e300;
    for (int a = 0; a < k; ++a) {
      const auto idx = slot_index(first + a);
      best = std::max(best, u[idx]);
      mean += out.p[idx] * u[idx];
      top = std::max(top, lambda * u[idx]);
    }
    out.regret = std::max(out.regret, best - mean);
    double z = 0;
    for (int a = 0; a < k; ++a) z += std::exp(lambda * u[slot_index(first + a)] - top);
    for (int a = 0; a < k; ++a) {
      const auto idx = slot_index(first + a);
      out.residual = std::max(out.residual, std::abs(out.p[idx] - std::exp(lambda * u[idx] - top) / z));
    }
  }
  return out;
}

Profile most_likely(const MixedGame& mixed, const std::vector<double>& p) {
  Profile s = mixed.game().preferred_profile();
  for (int i = 0; i < mixed.players(); ++i) {
    int best = mixed.first_slot(i);
    for (int a = mixed.first_slot(i); a <= mixed.last_slot(i); ++a) {
      // Exact ties (a vehicle indifferent for ever, e.g. between two slots it values the
      // same) go to the earliest slot, whatever the rounding of 0.5 against 0.5.
      if (p[slot_index(mixed.index(i, a))] > p[slot_index(mixed.index(i, best))] + 1e-9) best = a;
    }
    s[static_cast<std::size_t>(mixed.vehicle(i))] = best;
  }
  return s;
}

double payoff_range(const Game& g) {
  double save = 0, cost = 0;
  for (int i = 0; i < g.vehicle_count(); ++i) {
    save = std::max(save, g.best_share(g.vehicle_count()) * g.path_length(i));
    cost = std::max({cost, g.deviation(i, g.first_slot(i)), g.deviation(i, g.last_slot(i))});
  }
  return save + cost;
}

BranchRecorder::BranchRecorder(const MixedGame& mixed, QreBranch& branch, const QreSettings& settings)
    : mixed_(mixed), branch_(branch) {
  branch_.listed_probabilities = settings.listed_probabilities;
  branch_.mix_size = mixed.size();
}

void BranchRecorder::record(QrePoint point) {
  const Profile s = most_likely(mixed_, point.p);
  if (last_.empty()) {
    last_ = s;
    changed_at_.assign(static_cast<std::size_t>(mixed_.players()), 0.0);
  }
  for (int k = 0; k < mixed_.players(); ++k) {
    const auto i = static_cast<std::size_t>(mixed_.vehicle(k));
    if (s[i] != last_[i]) {
      last_[i] = s[i];
      changed_at_[static_cast<std::size_t>(k)] = point.lambda;
    }
  }
  branch_.points.push_back(std::move(point));
  std::vector<QrePoint>& points = branch_.points;
  if (static_cast<double>(points.size()) * mixed_.size() > branch_.listed_probabilities) {
    for (; thinned_to_ + 1 < points.size(); ++thinned_to_) {
      QrePoint& old = points[thinned_to_];
      if (!old.requested) std::vector<double>().swap(old.p);
    }
  }
}

void BranchRecorder::rewind(const Mark& mark, const std::vector<double>& p) {
  branch_.points.erase(branch_.points.begin() + static_cast<std::ptrdiff_t>(mark.points), branch_.points.end());
  last_ = mark.last;
  changed_at_ = mark.changed_at;
  // The last point is the one the branch's end reads: its probabilities come back.
  if (branch_.points.back().p.empty()) branch_.points.back().p = p;
  thinned_to_ = std::max<std::size_t>(1, std::min(thinned_to_, mark.points - 1));
}

const QreBranch& BranchRecorder::finish(StopReason stop, const std::string& message) {
  branch_.stop = stop;
  branch_.message = message;
  if (!branch_.points.empty()) {
    branch_.end_profile = most_likely(mixed_, branch_.points.back().p);
    branch_.end_is_equilibrium = is_equilibrium(mixed_, branch_.end_profile);
    branch_.settled = changed_at_;
  }
  return branch_;
}

}  // namespace platoon
