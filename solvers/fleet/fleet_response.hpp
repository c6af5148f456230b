#pragma once
/// A fleet's exact best response: the joint choice of slots for all of its trucks that
/// maximises the sum of their utilities, every other truck fixed. Not an enumeration of
/// |S|^k joint actions: a program over the slots in time order whose state is the set of
/// the fleet's trucks still waiting, bounded by what each waiting truck can still add.

#include <cstdint>
#include <optional>
#include <vector>

#include "model/game_state.hpp"
#include "model/players.hpp"
#include "solvers/solver.hpp"

namespace platoon {

/// Largest fleet whose joint best response is computed (one bit per truck in the program's
/// state); a larger fleet is a size-cap limit.
inline constexpr int kMaxFleetTrucks = 64;

/// Fleet programs with more unbounded transitions than this are also bounded by a
/// Lagrangian relaxation (prices on "each truck leaves once"); below it the plain bounds
/// are cheaper.
inline constexpr double kFleetPricingFrom = 1 << 16;

/// The message for a fleet above kMaxFleetTrucks.
std::string fleet_size_message(const Players& players, int p);

/// A fleet's best response and what it is worth to the fleet.
struct FleetResponse {
  std::vector<int> slots;  ///< per member (Players::members order): the joint action taken
  double value = 0;        ///< the fleet's utility (sum of its trucks' utilities) at `slots`
  double current = 0;      ///< at its current joint action
  bool moved = false;      ///< some joint action gains more than kTolerance: `slots` is new
};

/// The rule (docs/formats.md §2, fleet game): a fleet keeps its joint action unless some
/// joint action gains it more than kTolerance; it then takes, among the joint actions within
/// kTolerance of the best, the earliest when each is written as its departures in time
/// order, (slot, truck) pairs with one slot's trucks in file order, compared
/// lexicographically: the earliest first departure, then the earliest truck in file order
/// to take it, and so on. A fleet of one truck is SPEC §2's vehicle rule exactly (and is
/// answered by GameState::best_response).
class FleetResponder {
 public:
  FleetResponder(const Game& game, Players players);

  const Players& players() const { return players_; }
  /// Fleet p's best response to the others in `state`; nullopt when `watch` stopped it.
  /// Throws InvalidInput never; a fleet above kMaxFleetTrucks must be refused before.
  std::optional<FleetResponse> respond(const GameState& state, int p, StopWatch& watch);
  /// Whether fleet p has a joint change gaining it more than kTolerance: the question of
  /// an NE check, answered by one program whose floor is the current value plus the
  /// tolerance (no tie rule, no incumbent). nullopt when `watch` stopped it.
  std::optional<bool> improvable(const GameState& state, int p, StopWatch& watch);
  /// The fleet's utility at `state`: the sum of its trucks' utilities.
  double utility(const GameState& state, int p) const;
  /// Programs solved so far (the tie rule's passes included), for the reports.
  std::int64_t programs() const { return programs_; }
  /// See kFleetPricingFrom; tests set 0 to check the priced bounds where brute force can.
  void set_pricing_from(double transitions) { pricing_from_ = transitions; }

 private:
  const Game& game_;
  Players players_;
  std::int64_t programs_ = 0;
  double pricing_from_ = kFleetPricingFrom;
};

}  // namespace platoon
