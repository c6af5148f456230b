#pragma once
/// Fleet owners as players (the multi-fleet game of the paper's title): a fleet chooses
/// the slots of all its trucks at once and earns the sum of their utilities. Players come
/// from the instance's `fleet` field (Players::by_fleet); one truck per fleet is the
/// paper's game, one fleet owning every truck is the social optimum problem.

#include <optional>
#include <string>
#include <vector>

#include "model/players.hpp"
#include "solvers/enumeration/enumerate.hpp"
#include "solvers/markov/vehicle_dynamics.hpp"
#include "solvers/registry.hpp"

namespace platoon {

/// One fleet move of a cycle of fleet best responses.
struct FleetMove {
  int round = 0;
  int fleet = -1;
  Profile after;       ///< the whole profile after the move
  double gain = 0;     ///< what the move gained the fleet
  double welfare = 0;  ///< W after the move
};

/// What `fleet-best-response` reports besides its profile.
class FleetDynamicsReport : public SolverReport {
 public:
  int fleets = 0;
  std::int64_t fleet_moves = 0;  ///< joint changes (each may move several trucks)
  std::int64_t programs = 0;     ///< fleet best-response programs solved
  std::vector<FleetMove> cycle;  ///< status cycle: the moves from the revisited profile back to it

  void write_json(const Game& game, nlohmann::ordered_json& solution) const override;
  std::vector<std::string> csv_cells(const Game& game) const override;
  void write_text(const Game& game, std::ostream& out) const override;
  static std::vector<std::string> csv_columns();
};

/// What `fleet-enumerate` reports: the fleet-level NE with `enumerate`'s figures (W* is the
/// same social optimum), and where there is no fleet NE the sinks of fleet best-response
/// play instead.
class FleetEquilibriumSummary : public EquilibriumSummary {
 public:
  int fleets = 0;
  /// Set when the search was complete and found no fleet NE: random-order fleet best
  /// response from s = t, absorbed (its sinks are the sink equilibria it reaches).
  std::optional<EndDistribution> sinks;

  void write_json(const Game& game, nlohmann::ordered_json& solution) const override;
  std::vector<std::string> csv_cells(const Game& game) const override;
  void write_text(const Game& game, std::ostream& out) const override;
  static std::vector<std::string> csv_columns();
};

/// `fleet-best-response`: Algorithm 1 for fleets. From s = t, fleets sweep in file order of
/// their first truck, each replacing its joint action by its exact fleet best response
/// (fleet_response.hpp's rule); stops after a sweep without change (status equilibrium: a
/// fleet-level NE) or when a profile recurs at the same point of the sweep (status cycle,
/// the cycle reported). Nodes are sweeps, as for best-response.
SolverEntry fleet_best_response_solver();

/// `fleet-enumerate`: every fleet-level pure NE. Groups of vehicles that interact (the
/// independent sub-games, joined where a fleet spans several) are searched over the slots
/// in time order, abandoning a partial profile as soon as one truck's move would certainly
/// gain its fleet (exact between decided slots), each complete candidate checked against
/// every fleet's exact joint best response. Reports them with W*, the fleet PoA and PoS;
/// with none, the sinks of random-order fleet best response from s = t.
SolverEntry fleet_enumerate_solver();

/// Every group of vehicles whose fleet game is independent of the others': the
/// independent sub-games, joined when one fleet has trucks in several.
std::vector<std::vector<int>> fleet_groups(const Game& game, const Players& players);

}  // namespace platoon
