#pragma once
/// The network game: trucks with their own origins and destinations on a road network of
/// general topology, that leave their origin at a slot (as in the one-origin game) and may
/// wait at the hubs on their route; trucks that enter an edge at the same time form a
/// platoon on it. Its exact rules are docs/explanation/network-game.md; with one hub (every
/// truck at the same origin, no waiting after it) it is the one-origin game exactly.

#include <memory>
#include <string>
#include <vector>

#include "model/deviation_cost.hpp"
#include "model/instance.hpp"
#include "model/road_network.hpp"
#include "model/saving_model.hpp"

namespace platoon {

struct NetworkTruck {
  std::string id;
  int origin = -1, destination = -1;  ///< nodes
  std::vector<int> route;             ///< edges from origin to destination, in order
  double preferred = 0;               ///< t_i at the origin, seconds
  double earliest = 0, latest = 0;    ///< its window at the origin, holding t_i
  double max_wait = 0;                ///< seconds it may wait in all at the hubs after its origin
  std::string fleet;                  ///< owner; empty: a fleet of its own
};

struct NetworkInstance {
  std::string name;
  RoadNetwork network;
  std::shared_ptr<const SavingModel> saving;
  std::shared_ptr<const DeviationCost> deviation;  ///< of the departure at the origin
  double waiting_cost = 0;                         ///< dollars per second waited at a later hub
  std::vector<NetworkTruck> trucks;
};

/// The one-origin instance as a network game with one hub: the tree's edges with travel
/// times length / `speed` (m/s; any speed gives the same game), every truck from the root
/// on its tree path, no waiting after it.
NetworkInstance one_hub_network(const Instance& instance, double speed = 25.0);

/// One truck's plan: its slot at the origin (an index into its origin's slots) and when it
/// leaves each hub of its route after the origin (NetworkGame::waits_at), seconds.
struct TruckPlan {
  int origin_slot = -1;
  std::vector<double> departures;
  bool operator==(const TruckPlan& other) const = default;
};
using PlanProfile = std::vector<TruckPlan>;

/// A plan profile's figures (docs/explanation/network-game.md): per truck, its saving over
/// its edges and its cost (deviation at the origin plus waiting), and W, Phi.
struct NetworkEvaluation {
  std::vector<double> utilities, fuel_savings, costs;
  double fuel_saving = 0, cost = 0, welfare = 0, potential = 0;
};

class NetworkGame {
 public:
  explicit NetworkGame(NetworkInstance instance);

  const NetworkInstance& instance() const { return instance_; }
  const NetworkTruck& truck(int i) const { return instance_.trucks[static_cast<std::size_t>(i)]; }
  int truck_count() const { return static_cast<int>(instance_.trucks.size()); }

  /// The slots of node `origin`: the distinct preferred times of the trucks that start
  /// there and, where it is a hub, the times trucks pass it (hub_times), ascending.
  const std::vector<double>& origin_slots(int origin) const { return slots_[static_cast<std::size_t>(origin)]; }
  /// S_i: the range [first_slot(i), last_slot(i)] of its origin's slots inside its window.
  int first_slot(int i) const { return first_[static_cast<std::size_t>(i)]; }
  int last_slot(int i) const { return last_[static_cast<std::size_t>(i)]; }
  int preferred_slot(int i) const { return preferred_[static_cast<std::size_t>(i)]; }
  double slot_time(int i, int slot) const { return origin_slots(truck(i).origin)[static_cast<std::size_t>(slot)]; }

  /// Positions k in truck i's route whose tail node is a hub where it may wait (not its
  /// origin): it leaves that node at TruckPlan::departures[j] for the j-th of them.
  const std::vector<int>& waits_at(int i) const { return waits_at_[static_cast<std::size_t>(i)]; }
  /// The times a truck may leave hub `node` later than on arrival, ascending: every time a
  /// truck passes it when it leaves its origin at a preferred time of its origin inside
  /// its window and waits nowhere. A truck that waits there leaves at one of them, so it
  /// can meet a truck that does not wait.
  const std::vector<double>& hub_times(int node) const { return hub_times_[static_cast<std::size_t>(node)]; }

  /// The plans of truck i, in the order that decides ties (docs): by origin slot, then by
  /// departure at each hub in turn, leaving on arrival first.
  std::vector<TruckPlan> plans(int i) const;
  /// How many plans truck i has (plans(i).size(), counted without listing them: a truck
  /// with many hubs on its way can have more than can be listed).
  double plan_count(int i) const;
  /// The plan that leaves at its preferred slot and waits nowhere.
  TruckPlan preferred_plan(int i) const;
  /// Throws InvalidInput unless `plan` is one of plans(i).
  void check_plan(int i, const TruckPlan& plan) const;

  /// When truck i enters each edge of its route under `plan`.
  std::vector<double> entry_times(int i, const TruckPlan& plan) const;
  /// Its cost under `plan`: deviation at the origin plus waiting_cost per second waited.
  double cost(int i, const TruckPlan& plan) const;
  /// f(n), n >= 1.
  double saving(int n) const { return saving_[static_cast<std::size_t>(n)]; }
  /// r(n) = f(1) + ... + f(n).
  double potential_term(int n) const { return potential_term_[static_cast<std::size_t>(n)]; }

 private:
  NetworkInstance instance_;
  std::vector<std::vector<double>> slots_;  // per node
  std::vector<int> first_, last_, preferred_;
  std::vector<std::vector<int>> waits_at_;
  std::vector<std::vector<double>> hub_times_;  // per node
  std::vector<double> saving_, potential_term_;
};

/// Every truck's utility, W and Phi (docs): a truck saves f(n) d(e) on each edge of its
/// route, n the trucks that enter that edge at the same time, and pays its cost.
NetworkEvaluation evaluate(const NetworkGame& game, const PlanProfile& profile);

/// Whether no truck gains more than the tolerance (SPEC §2) by another plan.
bool is_network_equilibrium(const NetworkGame& game, const PlanProfile& profile);

}  // namespace platoon
