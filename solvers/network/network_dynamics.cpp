#include "solvers/network/network_dynamics.hpp"

#include <cmath>
#include <cstring>
#include <map>
#include <tuple>

#include "model/game.hpp"

namespace platoon {

std::size_t NetworkState::KeyHash::operator()(const Key& k) const {
  std::uint64_t bits = 0;
  std::memcpy(&bits, &k.time, sizeof bits);
  std::uint64_t h = (bits ^ (static_cast<std::uint64_t>(k.edge) * 0x9e3779b97f4a7c15ULL)) * 0xbf58476d1ce4e5b9ULL;
  return static_cast<std::size_t>(h ^ (h >> 31));
}

NetworkState::NetworkState(const NetworkGame& game, PlanProfile profile)
    : game_(game), profile_(std::move(profile)), entries_(profile_.size()) {
  for (int i = 0; i < game.truck_count(); ++i) {
    entries_[static_cast<std::size_t>(i)] = game.entry_times(i, profile_[static_cast<std::size_t>(i)]);
    const auto& route = game.truck(i).route;
    for (std::size_t k = 0; k < route.size(); ++k) ++counts_[{route[k], entries_[static_cast<std::size_t>(i)][k]}];
  }
}

void NetworkState::move(int i, const TruckPlan& plan) {
  const auto& route = game_.truck(i).route;
  std::vector<double>& entries = entries_[static_cast<std::size_t>(i)];
  for (std::size_t k = 0; k < route.size(); ++k) {
    const auto it = counts_.find({route[k], entries[k]});
    if (--it->second == 0) counts_.erase(it);
  }
  profile_[static_cast<std::size_t>(i)] = plan;
  entries = game_.entry_times(i, plan);
  for (std::size_t k = 0; k < route.size(); ++k) ++counts_[{route[k], entries[k]}];
}

int NetworkState::others(int i, int e, double time) const {
  const auto it = counts_.find({e, time});
  int n = it == counts_.end() ? 0 : it->second;
  const auto& route = game_.truck(i).route;
  for (std::size_t k = 0; k < route.size(); ++k)
    if (route[k] == e && entries_[static_cast<std::size_t>(i)][k] == time) --n;
  return n;
}

double NetworkState::utility(int i, const TruckPlan& plan) const {
  const RoadNetwork& net = game_.instance().network;
  const auto& route = game_.truck(i).route;
  const std::vector<double> entries = game_.entry_times(i, plan);
  double fuel = 0;
  for (std::size_t k = 0; k < route.size(); ++k)
    fuel += game_.saving(others(i, route[k], entries[k]) + 1) * net.edge(route[k]).length;
  return fuel - game_.cost(i, plan);
}

double network_utility(const NetworkGame& game, const PlanProfile& profile, int i, const TruckPlan& plan) {
  PlanProfile moved = profile;
  moved[static_cast<std::size_t>(i)] = plan;
  return evaluate(game, moved).utilities[static_cast<std::size_t>(i)];
}

TruckPlan network_best_response_by_brute_force(const NetworkGame& game, const PlanProfile& profile, int i) {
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

namespace {

/// Truck i's plans as stretches between its decision points (its origin, then each hub it
/// may wait at): from each (point, departure, time waited so far), the most it can still
/// get, fuel on the stretches ahead less waiting_cost per second waited in all.
class PlanProgram {
 public:
  PlanProgram(const NetworkGame& game, const NetworkState& state, int i)
      : game_(game), state_(state), i_(i), truck_(game.truck(i)), hubs_(game.waits_at(i)) {}

  /// Stretch d (0: from the origin) left at x: its fuel and when it reaches the next point.
  double stretch(std::size_t d, double x, double& arrival) {
    const RoadNetwork& net = game_.instance().network;
    const std::size_t from = d == 0 ? 0 : static_cast<std::size_t>(hubs_[d - 1]);
    const std::size_t to = d == hubs_.size() ? truck_.route.size() : static_cast<std::size_t>(hubs_[d]);
    double fuel = 0;
    double time = x;
    for (std::size_t k = from; k < to; ++k) {
      const int e = truck_.route[k];
      fuel += game_.saving(state_.others(i_, e, time) + 1) * net.edge(e).length;
      time += net.edge(e).travel_time;
    }
    arrival = time;
    return fuel;
  }

  /// The hub times at decision point d + 1 after `arrival` within what is left of the wait.
  template <class Visit>
  void options(std::size_t d, double arrival, double waited, Visit visit) const {
    visit(arrival, waited);  // on arrival
    const RoadNetwork& net = game_.instance().network;
    const std::vector<double>& later = game_.hub_times(net.edge(truck_.route[static_cast<std::size_t>(hubs_[d])]).from);
    for (auto it = std::upper_bound(later.begin(), later.end(), arrival); it != later.end(); ++it) {
      // The same test, in the same arithmetic, as NetworkGame::plans.
      if (*it - arrival > truck_.max_wait - waited) break;
      visit(*it, waited + (*it - arrival));
    }
  }

  /// The most from leaving point d at x having waited `waited`.
  double best(std::size_t d, double x, double waited) {
    const auto key = std::make_tuple(d, x, waited);
    if (const auto it = memo_.find(key); it != memo_.end()) return it->second;
    double arrival = 0;
    const double fuel = stretch(d, x, arrival);
    double most = -1e308;
    if (d == hubs_.size()) {
      most = fuel - game_.instance().waiting_cost * waited;
    } else {
      options(d, arrival, waited, [&](double leave, double w) { most = std::max(most, fuel + best(d + 1, leave, w)); });
    }
    memo_.emplace(key, most);
    return most;
  }

  /// The first plan from slot s, in plan order, whose value is at least `wanted` (one is).
  TruckPlan first_reaching(int s, double wanted) {
    TruckPlan plan;
    plan.origin_slot = s;
    const double beta = game_.instance().deviation->cost(game_.slot_time(i_, s), truck_.preferred);
    double x = game_.slot_time(i_, s), waited = 0, before = 0;
    for (std::size_t d = 0; d < hubs_.size(); ++d) {
      double arrival = 0;
      const double fuel = stretch(d, x, arrival);
      bool taken = false;
      options(d, arrival, waited, [&](double leave, double w) {
        if (!taken && before + fuel + best(d + 1, leave, w) - beta >= wanted) {
          taken = true;
          plan.departures.push_back(leave);
          x = leave;
          waited = w;
        }
      });
      before += fuel;
    }
    return plan;
  }

 private:
  const NetworkGame& game_;
  const NetworkState& state_;
  const int i_;
  const NetworkTruck& truck_;
  const std::vector<int>& hubs_;
  std::map<std::tuple<std::size_t, double, double>, double> memo_;
};

}  // namespace

TruckPlan network_best_response(const NetworkGame& game, const NetworkState& state, int i) {
  PlanProgram program(game, state, i);
  std::vector<double> total(static_cast<std::size_t>(game.last_slot(i) - game.first_slot(i) + 1));
  double most = -1e308;
  for (int s = game.first_slot(i); s <= game.last_slot(i); ++s) {
    const double beta = game.instance().deviation->cost(game.slot_time(i, s), game.truck(i).preferred);
    total[static_cast<std::size_t>(s - game.first_slot(i))] = program.best(0, game.slot_time(i, s), 0.0) - beta;
    most = std::max(most, total[static_cast<std::size_t>(s - game.first_slot(i))]);
  }
  const TruckPlan& current = state.profile()[static_cast<std::size_t>(i)];
  if (most <= state.utility(i, current) + kTolerance) return current;
  for (int s = game.first_slot(i); s <= game.last_slot(i); ++s)
    if (total[static_cast<std::size_t>(s - game.first_slot(i))] >= most - kTolerance)
      return program.first_reaching(s, most - kTolerance);
  return current;  // not reached: the best is among the slots
}

NetworkDynamics network_sweep_dynamics(const NetworkGame& game, int max_rounds) {
  NetworkDynamics out;
  PlanProfile start;
  for (int i = 0; i < game.truck_count(); ++i) start.push_back(game.preferred_plan(i));
  NetworkState state(game, std::move(start));
  while (out.rounds < max_rounds) {
    ++out.rounds;
    bool changed = false;
    for (int i = 0; i < game.truck_count(); ++i) {
      TruckPlan next = network_best_response(game, state, i);
      if (next == state.profile()[static_cast<std::size_t>(i)]) continue;
      state.move(i, next);
      ++out.moves;
      changed = true;
    }
    if (!changed) {
      out.converged = true;
      break;
    }
  }
  out.profile = state.profile();
  return out;
}

NetworkEquilibria network_equilibria_by_brute_force(const NetworkGame& game, double max_profiles) {
  NetworkEquilibria out;
  // Counted before any is listed: one truck alone may have more plans than fit in memory.
  out.profiles = 1;
  for (int i = 0; i < game.truck_count(); ++i) out.profiles *= game.plan_count(i);
  if (out.profiles > max_profiles) {
    out.complete = false;
    return out;
  }
  std::vector<std::vector<TruckPlan>> plans(static_cast<std::size_t>(game.truck_count()));
  for (int i = 0; i < game.truck_count(); ++i) plans[static_cast<std::size_t>(i)] = game.plans(i);
  const std::size_t n = plans.size();
  std::vector<std::size_t> pick(n, 0);
  PlanProfile profile(n);
  for (;;) {
    for (std::size_t i = 0; i < n; ++i) profile[i] = plans[i][pick[i]];
    const NetworkEvaluation ev = evaluate(game, profile);
    if (ev.welfare > out.optimum_welfare) {
      out.optimum_welfare = ev.welfare;
      out.social_optimum = profile;
    }
    if (ev.potential > out.max_potential) {
      out.max_potential = ev.potential;
      out.potential_maximiser = profile;
    }
    if (is_network_equilibrium(game, profile)) {
      out.equilibria.push_back(profile);
      out.best_welfare = std::max(out.best_welfare, ev.welfare);
      out.worst_welfare = std::min(out.worst_welfare, ev.welfare);
    }
    // The last truck fastest: the first truck's plans slowest.
    std::size_t i = n;
    while (i > 0 && ++pick[i - 1] == plans[i - 1].size()) pick[--i] = 0;
    if (i == 0) break;
  }
  // SPEC §2: W* / W where W > 0; 1 where W* = 0; none otherwise.
  const auto ratio = [&](double welfare) -> std::optional<double> {
    if (welfare > 0) return out.optimum_welfare / welfare;
    if (std::abs(out.optimum_welfare) <= kTolerance) return 1.0;
    return std::nullopt;
  };
  if (!out.equilibria.empty()) {
    out.price_of_anarchy = ratio(out.worst_welfare);
    out.price_of_stability = ratio(out.best_welfare);
  }
  return out;
}

}  // namespace platoon
