#pragma once
/// `random-order`: where play ends when vehicles revise in random order, as an exact
/// distribution (the Markov chain of revisions, absorbed), not a simulation.

#include "solvers/markov/vehicle_dynamics.hpp"
#include "solvers/registry.hpp"

namespace platoon {

/// Profiles the solver explores by default (option `max-states`).
inline constexpr std::int64_t kDefaultMaxStates = 10'000'000;

/// What `random-order` reports besides its profile: the whole end distribution.
class EndDistributionReport : public SolverReport {
 public:
  explicit EndDistributionReport(EndDistribution distribution) : distribution(std::move(distribution)) {}
  EndDistribution distribution;

  void write_json(const Game& game, nlohmann::ordered_json& solution) const override;
  std::vector<std::string> csv_cells(const Game& game) const override;
  void write_text(const Game& game, std::ostream& out) const override;
  std::vector<Profile> claimed_equilibria() const override;
  static std::vector<std::string> csv_columns();
};

/// max Phi from the exact dynamic program under `watch`, or nullopt (with `note` saying
/// why) when a limit stopped it before the maximum was proven.
std::optional<double> proven_potential_max(const Game& game, StopWatch& watch, std::string& note);

/// `random-order`: from s = t, a uniformly random vehicle revises at each step (option
/// `rule`: best response by SPEC §2's rule, or a random improving slot). Every move raises
/// the potential by more than the tolerance, so the reachable profiles form a DAG whose
/// sinks are pure NE; the exact probability of each, the expected W and Phi at the end, the
/// expected moves and revisions, and the probability of ending at a potential maximiser
/// (Phi's maximum from the exact dynamic program) are reported. `departures` is the most
/// likely end. Status `equilibrium`; `limit_reached` (size-cap) past `max-states` profiles.
SolverEntry random_order_solver();

}  // namespace platoon
