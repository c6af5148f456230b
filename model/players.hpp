#pragma once
/// Who decides which vehicles. The paper's game has one player per vehicle; a fleet-level
/// game has one player per owner (the instance's `fleet` field), who chooses the slots of
/// all its vehicles at once. The vehicle game's code never consults this: it is the
/// identity there.

#include <string>
#include <vector>

#include "model/game.hpp"

namespace platoon {

class Players {
 public:
  /// One player per vehicle, named by the vehicle's id, in file order.
  static Players one_per_vehicle(const Game& game);
  /// One player per fleet, in file order of each fleet's first vehicle; a vehicle without
  /// `fleet` is a fleet of its own, named by its id.
  static Players by_fleet(const Game& game);

  int count() const { return static_cast<int>(members_.size()); }
  /// The vehicles player p decides, ascending.
  const std::vector<int>& members(int p) const { return members_[static_cast<std::size_t>(p)]; }
  /// The player that decides vehicle i.
  int player_of(int i) const { return player_of_[static_cast<std::size_t>(i)]; }
  const std::string& name(int p) const { return names_[static_cast<std::size_t>(p)]; }
  /// True when every player decides exactly one vehicle (the paper's game).
  bool one_vehicle_each() const { return count() == static_cast<int>(player_of_.size()); }

 private:
  std::vector<std::vector<int>> members_;
  std::vector<int> player_of_;
  std::vector<std::string> names_;
};

}  // namespace platoon
