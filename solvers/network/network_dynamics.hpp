#pragma once
/// The network game's best response, its Algorithm 1 and its pure NE by brute force
/// (docs/explanation/network-game.md). Not yet behind the registry: the registry's entries
/// take the one-origin Game.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <unordered_map>
#include <vector>

#include "model/network_game.hpp"

namespace platoon {

/// A plan profile with how many trucks enter each (edge, time): what a truck's saving on
/// an edge depends on, kept up to date as trucks change plans.
class NetworkState {
 public:
  NetworkState(const NetworkGame& game, PlanProfile profile);

  const PlanProfile& profile() const { return profile_; }
  /// Truck i changes to `plan`.
  void move(int i, const TruckPlan& plan);
  /// Trucks other than i that enter edge e at `time`.
  int others(int i, int e, double time) const;
  /// Truck i's utility under `plan`, the others where they are: the sums evaluate() makes,
  /// in its order.
  double utility(int i, const TruckPlan& plan) const;

 private:
  struct Key {
    int edge;
    double time;
    bool operator==(const Key& other) const = default;
  };
  struct KeyHash {
    std::size_t operator()(const Key& k) const;
  };
  const NetworkGame& game_;
  PlanProfile profile_;
  std::vector<std::vector<double>> entries_;  // per truck, per route edge
  std::unordered_map<Key, int, KeyHash> counts_;
};

/// Truck i's utility under `plan` with the others where `profile` puts them.
double network_utility(const NetworkGame& game, const PlanProfile& profile, int i, const TruckPlan& plan);

/// SPEC §2's rule over NetworkGame::plans, in their order: the current plan unless some
/// plan gains more than the tolerance; then the first plan within the tolerance of the
/// best. A dynamic program over the hubs of its route, per origin slot (a plan's saving is
/// a sum over the stretches between the hubs, each fixed by when it leaves the hub before):
/// the best value from each (hub, departure, time waited so far) on, then the first plan in
/// order whose value is within the tolerance of the best; the move is decided on the
/// utilities of the current and the chosen plan, summed as evaluate() sums them.
TruckPlan network_best_response(const NetworkGame& game, const NetworkState& state, int i);
/// The same rule by trying every plan: the reference the tests hold the program to.
TruckPlan network_best_response_by_brute_force(const NetworkGame& game, const PlanProfile& profile, int i);

struct NetworkDynamics {
  PlanProfile profile;
  int rounds = 0;  ///< sweeps, the last (unchanged) one included
  int moves = 0;
  bool converged = false;  ///< false when max_rounds stopped it
};

/// Algorithm 1: from every truck's preferred plan, sweep the trucks in file order, each
/// taking its best response to the current profile, until a sweep changes nothing (an NE:
/// a finite potential game) or `max_rounds` sweeps.
NetworkDynamics network_sweep_dynamics(const NetworkGame& game, int max_rounds = 100000);

/// Every pure NE by trying every plan profile, in the order of the plans (the first truck
/// slowest), with W* and max Phi over all of them and PoA, PoS (SPEC §2's rule for
/// non-positive denominators); empty and `complete` false when there are more than
/// `max_profiles`.
struct NetworkEquilibria {
  std::vector<PlanProfile> equilibria;
  double profiles = 0;  ///< how many plan profiles there are
  bool complete = true;
  PlanProfile social_optimum, potential_maximiser;  ///< the first of each in that order
  double optimum_welfare = -1e308, max_potential = -1e308;
  double best_welfare = -1e308, worst_welfare = 1e308;  ///< over the NE
  std::optional<double> price_of_anarchy, price_of_stability;
};
NetworkEquilibria network_equilibria_by_brute_force(const NetworkGame& game, double max_profiles = 2e6);

}  // namespace platoon
