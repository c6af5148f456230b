#pragma once
/// The network game's best response, its Algorithm 1 and its pure NE by brute force
/// (docs/explanation/network-game.md). Not yet behind the registry: the registry's entries
/// take the one-origin Game.

#include <cstddef>
#include <vector>

#include "model/network_game.hpp"

namespace platoon {

/// Truck i's utility under `plan` with the others where `profile` puts them.
double network_utility(const NetworkGame& game, const PlanProfile& profile, int i, const TruckPlan& plan);

/// SPEC §2's rule, plans in NetworkGame::plans order: the current plan unless some plan
/// gains more than the tolerance; then the first plan within the tolerance of the best.
TruckPlan network_best_response(const NetworkGame& game, const PlanProfile& profile, int i);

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
/// slowest); empty and `complete` false when there are more than `max_profiles`.
struct NetworkEquilibria {
  std::vector<PlanProfile> equilibria;
  double profiles = 0;  ///< how many plan profiles there are
  bool complete = true;
};
NetworkEquilibria network_equilibria_by_brute_force(const NetworkGame& game, double max_profiles = 2e6);

}  // namespace platoon
