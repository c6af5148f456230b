#include "model/subgames.hpp"

#include <algorithm>
#include <numeric>

namespace platoon {

std::vector<std::vector<int>> independent_subgames(const Game& game) {
  const int n = game.vehicle_count();
  std::vector<int> order(static_cast<std::size_t>(n));
  std::iota(order.begin(), order.end(), 0);
  // Within one branch out of the origin, sorted by first slot, a vehicle joins the running
  // group while its window starts before the group's windows end.
  std::sort(order.begin(), order.end(), [&](int a, int b) {
    if (game.root_branch(a) != game.root_branch(b)) return game.root_branch(a) < game.root_branch(b);
    if (game.first_slot(a) != game.first_slot(b)) return game.first_slot(a) < game.first_slot(b);
    return a < b;
  });
  std::vector<std::vector<int>> groups;
  int branch = -1;
  int reach = -1;
  for (int i : order) {
    if (groups.empty() || game.root_branch(i) != branch || game.first_slot(i) > reach) {
      groups.emplace_back();
      branch = game.root_branch(i);
      reach = -1;
    }
    groups.back().push_back(i);
    reach = std::max(reach, game.last_slot(i));
  }
  for (auto& g : groups) std::sort(g.begin(), g.end());
  std::sort(groups.begin(), groups.end(), [](const auto& a, const auto& b) { return a.front() < b.front(); });
  return groups;
}

}  // namespace platoon

namespace platoon {

Subgame make_subgame(const Game& game, const std::vector<int>& members) {
  Subgame sub;
  sub.vehicles = members;
  sub.first_slot = game.slot_count();
  for (int i : members) {
    sub.first_slot = std::min(sub.first_slot, game.first_slot(i));
    sub.last_slot = std::max(sub.last_slot, game.last_slot(i));
  }
  std::vector<int> local(static_cast<std::size_t>(game.network().edge_count()), -1);
  for (int i : members) {
    std::vector<int> path;
    std::vector<double> lengths;
    for (int e : game.path(i)) {
      int& id = local[static_cast<std::size_t>(e)];
      if (id < 0) id = sub.edge_count++;
      path.push_back(id);
      lengths.push_back(game.edge_length(e));
    }
    sub.paths.push_back(std::move(path));
    sub.lengths.push_back(std::move(lengths));
  }
  sub.users.assign(static_cast<std::size_t>(sub.edge_count), 0);
  for (std::size_t k = 0; k < sub.paths.size(); ++k) {
    for (int e : sub.paths[k]) sub.users[static_cast<std::size_t>(e)] |= std::uint64_t{1} << k;
  }
  sub.starts.assign(static_cast<std::size_t>(sub.slot_span()), 0);
  sub.ends.assign(static_cast<std::size_t>(sub.slot_span()), 0);
  for (std::size_t k = 0; k < members.size(); ++k) {
    const std::uint64_t bit = std::uint64_t{1} << k;
    sub.starts[static_cast<std::size_t>(game.first_slot(members[k]) - sub.first_slot)] |= bit;
    sub.ends[static_cast<std::size_t>(game.last_slot(members[k]) - sub.first_slot)] |= bit;
    sub.all |= bit;
  }
  sub.in_window.assign(static_cast<std::size_t>(sub.slot_span()), 0);
  for (std::size_t k = 0; k < members.size(); ++k) {
    const int i = members[k];
    sub.deviation_offset.push_back(static_cast<int>(sub.deviations.size()) - (game.first_slot(i) - sub.first_slot));
    for (int slot = game.first_slot(i); slot <= game.last_slot(i); ++slot) {
      sub.deviations.push_back(game.deviation(i, slot));
      sub.in_window[static_cast<std::size_t>(slot - sub.first_slot)] |= std::uint64_t{1} << k;
    }
  }
  const std::size_t span = static_cast<std::size_t>(sub.slot_span()) + 1;
  sub.least_costs.assign(members.size() * span, 1e308);
  for (std::size_t k = 0; k < members.size(); ++k) {
    const int lo = game.first_slot(members[k]) - sub.first_slot;
    for (int t = game.last_slot(members[k]) - sub.first_slot; t >= 0; --t) {
      const double here = t >= lo ? sub.deviation(static_cast<int>(k), t) : 1e308;
      sub.least_costs[k * span + static_cast<std::size_t>(t)] =
          std::min(here, sub.least_costs[k * span + static_cast<std::size_t>(t) + 1]);
    }
  }
  sub.edge_lengths.assign(static_cast<std::size_t>(sub.edge_count), 0.0);
  for (std::size_t k = 0; k < sub.paths.size(); ++k) {
    for (std::size_t j = 0; j < sub.paths[k].size(); ++j) {
      sub.edge_lengths[static_cast<std::size_t>(sub.paths[k][j])] = sub.lengths[k][j];
    }
  }
  return sub;
}

std::string subgame_size_message(std::size_t members) {
  return "a sub-game of " + std::to_string(members) + " vehicles exceeds the exact search's " +
         std::to_string(kMaxSubgameVehicles);
}

}  // namespace platoon
