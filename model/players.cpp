#include "model/players.hpp"

#include <unordered_map>

namespace platoon {

Players Players::one_per_vehicle(const Game& game) {
  Players out;
  for (int i = 0; i < game.vehicle_count(); ++i) {
    out.members_.push_back({i});
    out.player_of_.push_back(i);
    out.names_.push_back(game.vehicle(i).id);
  }
  return out;
}

Players Players::by_fleet(const Game& game) {
  Players out;
  // A vehicle without a fleet is keyed by its id, which no fleet name can shadow: fleet
  // names and ids live in separate maps.
  std::unordered_map<std::string, int> fleets;
  for (int i = 0; i < game.vehicle_count(); ++i) {
    const Vehicle& v = game.vehicle(i);
    int p = -1;
    if (!v.fleet.empty()) {
      auto [it, fresh] = fleets.try_emplace(v.fleet, out.count());
      p = it->second;
      if (fresh) {
        out.members_.emplace_back();
        out.names_.push_back(v.fleet);
      }
    } else {
      p = out.count();
      out.members_.emplace_back();
      out.names_.push_back(v.id);
    }
    out.members_[static_cast<std::size_t>(p)].push_back(i);
    out.player_of_.push_back(p);
  }
  return out;
}

}  // namespace platoon
