#include "solvers/network/network_dynamics.hpp"

#include "model/game.hpp"

namespace platoon {

double network_utility(const NetworkGame& game, const PlanProfile& profile, int i, const TruckPlan& plan) {
  PlanProfile moved = profile;
  moved[static_cast<std::size_t>(i)] = plan;
  return evaluate(game, moved).utilities[static_cast<std::size_t>(i)];
}

TruckPlan network_best_response(const NetworkGame& game, const PlanProfile& profile, int i) {
  const std::vector<TruckPlan> plans = game.plans(i);
  std::vector<double> value(plans.size());
  double best = -1e308;
  for (std::size_t p = 0; p < plans.size(); ++p) {
    value[p] = network_utility(game, profile, i, plans[p]);
    best = std::max(best, value[p]);
  }
  const TruckPlan& current = profile[static_cast<std::size_t>(i)];
  if (best <= network_utility(game, profile, i, current) + kTolerance) return current;
  for (std::size_t p = 0; p < plans.size(); ++p)
    if (value[p] >= best - kTolerance) return plans[p];
  return current;  // not reached: the best is among the plans
}

NetworkDynamics network_sweep_dynamics(const NetworkGame& game, int max_rounds) {
  NetworkDynamics out;
  for (int i = 0; i < game.truck_count(); ++i) out.profile.push_back(game.preferred_plan(i));
  while (out.rounds < max_rounds) {
    ++out.rounds;
    bool changed = false;
    for (int i = 0; i < game.truck_count(); ++i) {
      TruckPlan next = network_best_response(game, out.profile, i);
      if (next == out.profile[static_cast<std::size_t>(i)]) continue;
      out.profile[static_cast<std::size_t>(i)] = std::move(next);
      ++out.moves;
      changed = true;
    }
    if (!changed) {
      out.converged = true;
      break;
    }
  }
  return out;
}

NetworkEquilibria network_equilibria_by_brute_force(const NetworkGame& game, double max_profiles) {
  NetworkEquilibria out;
  std::vector<std::vector<TruckPlan>> plans;
  out.profiles = 1;
  for (int i = 0; i < game.truck_count(); ++i) {
    plans.push_back(game.plans(i));
    out.profiles *= static_cast<double>(plans.back().size());
  }
  if (out.profiles > max_profiles) {
    out.complete = false;
    return out;
  }
  const std::size_t n = plans.size();
  std::vector<std::size_t> pick(n, 0);
  PlanProfile profile(n);
  for (;;) {
    for (std::size_t i = 0; i < n; ++i) profile[i] = plans[i][pick[i]];
    if (is_network_equilibrium(game, profile)) out.equilibria.push_back(profile);
    // The last truck fastest: the first truck's plans slowest.
    std::size_t i = n;
    while (i > 0 && ++pick[i - 1] == plans[i - 1].size()) pick[--i] = 0;
    if (i == 0) return out;
  }
}

}  // namespace platoon
