#pragma once
/// Independent sub-games: vehicles that can never share both a slot and an edge do not
/// affect each other's utilities, so the game splits into a product of smaller games.

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "model/game.hpp"

namespace platoon {

/// Groups of vehicles (each ascending) such that two vehicles in different groups never
/// share a slot and an edge: either their windows share no slot or they leave the origin
/// by different edges. Utilities, W and Phi are sums over the groups, and a profile is an
/// NE exactly when its restriction to every group is. Groups come in order of their
/// smallest vehicle.
std::vector<std::vector<int>> independent_subgames(const Game& game);

}  // namespace platoon

namespace platoon {

/// One independent sub-game, prepared for exact search: member k is bit k of a mask,
/// its path is renumbered onto the edges the members use.
struct Subgame {
  std::vector<int> vehicles;                 ///< global indices; bit k stands for vehicles[k]
  int first_slot = 0;                        ///< earliest slot any member may take
  int last_slot = -1;                        ///< latest
  int edge_count = 0;                        ///< edges some member uses
  std::vector<std::vector<int>> paths;       ///< per member, local edge ids, origin first
  std::vector<std::vector<double>> lengths;  ///< d(e) along each path
  std::vector<std::uint64_t> starts;         ///< per slot from first_slot: members whose window opens there
  std::vector<std::uint64_t> ends;           ///< members whose window closes there
  std::vector<std::uint64_t> users;          ///< per local edge: members that traverse it
  std::uint64_t all = 0;                     ///< every member's bit
  std::vector<std::uint64_t> in_window;      ///< per slot from first_slot: members whose window holds it

  int size() const { return static_cast<int>(vehicles.size()); }
  int slot_span() const { return last_slot - first_slot + 1; }
  /// beta of member k at slot index t (from first_slot), t inside k's window; the searches
  /// read it in their inner loops, so it is tabulated once.
  double deviation(int k, int t) const {
    const std::ptrdiff_t at = static_cast<std::ptrdiff_t>(deviation_offset[static_cast<std::size_t>(k)]) + t;
    return deviations[static_cast<std::size_t>(at)];
  }

  /// min beta of member k over the slots of its window at slot index t or later
  /// (0 <= t <= slot_span()); 1e308 past its window. Both searches bound with it.
  double least_cost(int k, int t) const {
    return least_costs[static_cast<std::size_t>(k) * (static_cast<std::size_t>(slot_span()) + 1) +
                       static_cast<std::size_t>(t)];
  }

  std::vector<double> deviations;     ///< per member, its window's slots in order
  std::vector<int> deviation_offset;  ///< where member k's row would hold slot index 0
  std::vector<double> least_costs;    ///< per member, slot_span() + 1 entries, see least_cost
  std::vector<double> edge_lengths;   ///< d(e) per local edge
};

/// Largest sub-game the exact searches take (one bit per member in a 64-bit mask).
inline constexpr int kMaxSubgameVehicles = 64;

/// The one message for a sub-game above kMaxSubgameVehicles.
std::string subgame_size_message(std::size_t members);

/// Prepares `members` (ascending, at most kMaxSubgameVehicles) for exact search.
Subgame make_subgame(const Game& game, const std::vector<int>& members);

}  // namespace platoon
