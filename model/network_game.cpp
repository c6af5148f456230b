#include "model/network_game.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <tuple>

#include "model/errors.hpp"
#include "model/game.hpp"

namespace platoon {
namespace {

std::string truck_path(std::size_t i) { return "trucks[" + std::to_string(i) + "]"; }

void sort_unique(std::vector<double>& times) {
  std::sort(times.begin(), times.end());
  times.erase(std::unique(times.begin(), times.end()), times.end());
}

}  // namespace

NetworkInstance one_hub_network(const Instance& instance, double speed) {
  NetworkInstance out;
  out.name = instance.name;
  const RoadTree& tree = instance.network;
  for (int v = 0; v < tree.node_count(); ++v) out.network.add_node(tree.node_name(v), v == tree.root());
  for (int e = 0; e < tree.edge_count(); ++e) {
    const RoadSegment& s = tree.segment(e);
    out.network.add_edge(s.from, s.to, s.length, s.length / speed);
  }
  out.saving = instance.saving;
  out.deviation = instance.deviation;
  out.waiting_cost = 0;
  for (const Vehicle& v : instance.vehicles) {
    NetworkTruck t;
    t.id = v.id;
    // Node and edge indices are the tree's: added in the same order.
    t.origin = tree.root();
    t.destination = v.destination;
    t.route = tree.path_to(v.destination);
    t.preferred = v.preferred;
    t.earliest = v.earliest;
    t.latest = v.latest;
    t.fleet = v.fleet;
    out.trucks.push_back(std::move(t));
  }
  return out;
}

NetworkGame::NetworkGame(NetworkInstance instance) : instance_(std::move(instance)) {
  const RoadNetwork& net = instance_.network;
  if (!instance_.saving || !instance_.deviation)
    throw InvalidInput("", "a network game needs saving and deviation models");
  if (!std::isfinite(instance_.waiting_cost) || instance_.waiting_cost < 0)
    throw InvalidInput("waiting.cost", "must be finite and >= 0");
  if (instance_.trucks.empty()) throw InvalidInput("trucks", "needs at least one truck");
  const std::size_t n = instance_.trucks.size();
  std::vector<std::vector<double>> base(static_cast<std::size_t>(net.node_count()));
  for (std::size_t i = 0; i < n; ++i) {
    const NetworkTruck& t = instance_.trucks[i];
    const std::string where = truck_path(i);
    if (t.route.empty()) throw InvalidInput(where + ".route", "is empty");
    int at = t.origin;
    for (std::size_t k = 0; k < t.route.size(); ++k) {
      const NetworkEdge& e = net.edge(t.route[k]);
      if (e.from != at)
        throw InvalidInput(where + ".route", "edge " + std::to_string(k) + " does not leave where the one before ends");
      at = e.to;
    }
    if (at != t.destination) throw InvalidInput(where + ".route", "does not end at the destination");
    if (!(std::isfinite(t.preferred) && std::isfinite(t.earliest) && std::isfinite(t.latest)) ||
        !(t.earliest <= t.preferred && t.preferred <= t.latest))
      throw InvalidInput(where + ".window", "must be finite and hold the preferred time");
    if (!std::isfinite(t.max_wait) || t.max_wait < 0)
      throw InvalidInput(where + ".max_wait", "must be finite and >= 0");
    base[static_cast<std::size_t>(t.origin)].push_back(t.preferred);
  }
  for (auto& times : base) sort_unique(times);
  // Where each truck may wait, and the times trucks pass the hubs when nobody waits.
  hub_times_.assign(static_cast<std::size_t>(net.node_count()), {});
  waits_at_.assign(n, {});
  for (std::size_t i = 0; i < n; ++i) {
    const NetworkTruck& t = instance_.trucks[i];
    for (std::size_t k = 1; k < t.route.size(); ++k)
      if (net.is_hub(net.edge(t.route[k]).from)) waits_at_[i].push_back(static_cast<int>(k));
    if (waits_at_[i].empty()) continue;
    for (double s : base[static_cast<std::size_t>(t.origin)]) {
      if (s < t.earliest || s > t.latest) continue;
      double time = s;
      std::size_t next = 0;
      for (std::size_t k = 0; k < t.route.size() && next < waits_at_[i].size(); ++k) {
        if (static_cast<int>(k) == waits_at_[i][next]) {
          hub_times_[static_cast<std::size_t>(net.edge(t.route[k]).from)].push_back(time);
          ++next;
        }
        time += net.edge(t.route[k]).travel_time;
      }
    }
  }
  for (auto& times : hub_times_) sort_unique(times);
  slots_ = base;
  for (int v = 0; v < net.node_count(); ++v) {
    if (!net.is_hub(v)) continue;
    auto& slots = slots_[static_cast<std::size_t>(v)];
    slots.insert(slots.end(), hub_times_[static_cast<std::size_t>(v)].begin(),
                 hub_times_[static_cast<std::size_t>(v)].end());
    sort_unique(slots);
  }
  first_.resize(n);
  last_.resize(n);
  preferred_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const NetworkTruck& t = instance_.trucks[i];
    const auto& slots = slots_[static_cast<std::size_t>(t.origin)];
    first_[i] = static_cast<int>(std::lower_bound(slots.begin(), slots.end(), t.earliest) - slots.begin());
    last_[i] = static_cast<int>(std::upper_bound(slots.begin(), slots.end(), t.latest) - slots.begin()) - 1;
    preferred_[i] = static_cast<int>(std::lower_bound(slots.begin(), slots.end(), t.preferred) - slots.begin());
  }
  saving_.assign(n + 1, 0.0);
  potential_term_.assign(n + 1, 0.0);
  for (std::size_t k = 1; k <= n; ++k) {
    saving_[k] = instance_.saving->per_metre(static_cast<int>(k));
    potential_term_[k] = potential_term_[k - 1] + saving_[k];
  }
}

std::vector<TruckPlan> NetworkGame::plans(int i) const {
  const NetworkTruck& t = truck(i);
  const RoadNetwork& net = instance_.network;
  const std::vector<int>& hubs = waits_at(i);
  std::vector<TruckPlan> out;
  TruckPlan plan;
  plan.departures.assign(hubs.size(), 0.0);
  // Depth first over the hubs: `time` when it leaves the last hub decided, position k.
  const auto extend = [&](const auto& self, std::size_t j, double time, std::size_t k, double waited) -> void {
    if (j == hubs.size()) {
      out.push_back(plan);
      return;
    }
    for (; k < static_cast<std::size_t>(hubs[j]); ++k) time += net.edge(t.route[k]).travel_time;
    plan.departures[j] = time;  // on arrival
    self(self, j + 1, time, k, waited);
    const std::vector<double>& later = hub_times(net.edge(t.route[k]).from);
    for (auto it = std::upper_bound(later.begin(), later.end(), time); it != later.end(); ++it) {
      if (*it - time > t.max_wait - waited) break;
      plan.departures[j] = *it;
      self(self, j + 1, *it, k, waited + (*it - time));
    }
  };
  for (int s = first_slot(i); s <= last_slot(i); ++s) {
    plan.origin_slot = s;
    extend(extend, 0, slot_time(i, s), 0, 0.0);
  }
  return out;
}

double NetworkGame::plan_count(int i) const {
  const NetworkTruck& t = truck(i);
  const RoadNetwork& net = instance_.network;
  const std::vector<int>& hubs = waits_at(i);
  // The plans from hub j on, left of the wait and time being what plans() has there.
  std::map<std::tuple<std::size_t, double, double>, double> memo;
  const auto count = [&](const auto& self, std::size_t j, double time, std::size_t k, double waited) -> double {
    if (j == hubs.size()) return 1.0;
    const auto key = std::make_tuple(j, time, waited);
    if (const auto it = memo.find(key); it != memo.end()) return it->second;
    double arrival = time;
    for (std::size_t q = k; q < static_cast<std::size_t>(hubs[j]); ++q) arrival += net.edge(t.route[q]).travel_time;
    const std::size_t at = static_cast<std::size_t>(hubs[j]);
    double n = self(self, j + 1, arrival, at, waited);
    const std::vector<double>& later = hub_times(net.edge(t.route[at]).from);
    for (auto it = std::upper_bound(later.begin(), later.end(), arrival); it != later.end(); ++it) {
      if (*it - arrival > t.max_wait - waited) break;
      n += self(self, j + 1, *it, at, waited + (*it - arrival));
    }
    memo.emplace(key, n);
    return n;
  };
  double total = 0;
  for (int s = first_slot(i); s <= last_slot(i); ++s) total += count(count, 0, slot_time(i, s), 0, 0.0);
  return total;
}

TruckPlan NetworkGame::preferred_plan(int i) const {
  // The first plan of the preferred slot waits nowhere.
  TruckPlan plan;
  plan.origin_slot = preferred_slot(i);
  const RoadNetwork& net = instance_.network;
  double time = slot_time(i, plan.origin_slot);
  std::size_t k = 0;
  for (int hub : waits_at(i)) {
    for (; k < static_cast<std::size_t>(hub); ++k) time += net.edge(truck(i).route[k]).travel_time;
    plan.departures.push_back(time);
  }
  return plan;
}

void NetworkGame::check_plan(int i, const TruckPlan& plan) const {
  const std::vector<TruckPlan> all = plans(i);
  if (std::find(all.begin(), all.end(), plan) == all.end())
    throw InvalidInput(truck_path(static_cast<std::size_t>(i)), "the plan is not one of the truck's");
}

std::vector<double> NetworkGame::entry_times(int i, const TruckPlan& plan) const {
  const NetworkTruck& t = truck(i);
  const RoadNetwork& net = instance_.network;
  const std::vector<int>& hubs = waits_at(i);
  std::vector<double> entries(t.route.size());
  double time = slot_time(i, plan.origin_slot);
  std::size_t next = 0;
  for (std::size_t k = 0; k < t.route.size(); ++k) {
    if (next < hubs.size() && static_cast<int>(k) == hubs[next]) time = plan.departures[next++];
    entries[k] = time;
    time += net.edge(t.route[k]).travel_time;
  }
  return entries;
}

double NetworkGame::cost(int i, const TruckPlan& plan) const {
  const NetworkTruck& t = truck(i);
  const RoadNetwork& net = instance_.network;
  double waited = 0;
  double time = slot_time(i, plan.origin_slot);
  std::size_t k = 0;
  for (std::size_t j = 0; j < waits_at(i).size(); ++j) {
    for (; k < static_cast<std::size_t>(waits_at(i)[j]); ++k) time += net.edge(t.route[k]).travel_time;
    waited += plan.departures[j] - time;
    time = plan.departures[j];
  }
  return instance_.deviation->cost(slot_time(i, plan.origin_slot), t.preferred) + instance_.waiting_cost * waited;
}

namespace {

/// How many trucks enter each (edge, time): the resources of the congestion game.
using Resources = std::map<std::pair<int, double>, int>;

Resources count_resources(const NetworkGame& game, const PlanProfile& profile,
                          std::vector<std::vector<double>>& entries) {
  Resources counts;
  entries.resize(profile.size());
  for (int i = 0; i < game.truck_count(); ++i) {
    entries[static_cast<std::size_t>(i)] = game.entry_times(i, profile[static_cast<std::size_t>(i)]);
    const auto& route = game.truck(i).route;
    for (std::size_t k = 0; k < route.size(); ++k) ++counts[{route[k], entries[static_cast<std::size_t>(i)][k]}];
  }
  return counts;
}

}  // namespace

NetworkEvaluation evaluate(const NetworkGame& game, const PlanProfile& profile) {
  const RoadNetwork& net = game.instance().network;
  std::vector<std::vector<double>> entries;
  const Resources counts = count_resources(game, profile, entries);
  NetworkEvaluation out;
  const std::size_t n = profile.size();
  out.utilities.resize(n);
  out.fuel_savings.resize(n);
  out.costs.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const auto& route = game.truck(static_cast<int>(i)).route;
    // Summed in route order, as the one-origin game sums its path.
    double fuel = 0;
    for (std::size_t k = 0; k < route.size(); ++k)
      fuel += game.saving(counts.at({route[k], entries[i][k]})) * net.edge(route[k]).length;
    const double cost = game.cost(static_cast<int>(i), profile[i]);
    out.fuel_savings[i] = fuel;
    out.costs[i] = cost;
    out.utilities[i] = fuel - cost;
    out.fuel_saving += fuel;
    out.cost += cost;
  }
  for (const auto& [resource, count] : counts)
    out.potential += game.potential_term(count) * net.edge(resource.first).length;
  out.potential -= out.cost;
  out.welfare = out.fuel_saving - out.cost;
  return out;
}

bool is_network_equilibrium(const NetworkGame& game, const PlanProfile& profile) {
  const RoadNetwork& net = game.instance().network;
  std::vector<std::vector<double>> entries;
  const Resources counts = count_resources(game, profile, entries);
  const NetworkEvaluation now = evaluate(game, profile);
  for (int i = 0; i < game.truck_count(); ++i) {
    const auto& route = game.truck(i).route;
    for (const TruckPlan& plan : game.plans(i)) {
      if (plan == profile[static_cast<std::size_t>(i)]) continue;
      const std::vector<double> moved = game.entry_times(i, plan);
      double fuel = 0;
      for (std::size_t k = 0; k < route.size(); ++k) {
        const auto it = counts.find({route[k], moved[k]});
        int others = it == counts.end() ? 0 : it->second;
        if (entries[static_cast<std::size_t>(i)][k] == moved[k]) --others;  // its own entry there
        fuel += game.saving(others + 1) * net.edge(route[k]).length;
      }
      if (fuel - game.cost(i, plan) > now.utilities[static_cast<std::size_t>(i)] + kTolerance) return false;
    }
  }
  return true;
}

}  // namespace platoon
