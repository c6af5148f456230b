#include "model/game.hpp"

#include <algorithm>
#include <sstream>

#include "model/errors.hpp"

namespace platoon {

Game::Game(Instance instance) : instance_(std::move(instance)) {
  const int n = vehicle_count();
  for (const Vehicle& v : instance_.vehicles) slots_.push_back(v.preferred);
  std::sort(slots_.begin(), slots_.end());
  slots_.erase(std::unique(slots_.begin(), slots_.end()), slots_.end());

  actions_.reserve(static_cast<std::size_t>(n));
  for (const Vehicle& v : instance_.vehicles) {
    const auto lo = std::lower_bound(slots_.begin(), slots_.end(), v.earliest);
    const auto hi = std::upper_bound(slots_.begin(), slots_.end(), v.latest);
    const auto t = std::lower_bound(slots_.begin(), slots_.end(), v.preferred);
    actions_.push_back({static_cast<int>(lo - slots_.begin()), static_cast<int>(hi - slots_.begin()) - 1,
                        static_cast<int>(t - slots_.begin())});
  }

  const RoadTree& tree = network();
  path_offset_.assign(static_cast<std::size_t>(tree.node_count()) + 1, -1);
  for (const Vehicle& v : instance_.vehicles) {
    auto& offset = path_offset_[static_cast<std::size_t>(v.destination)];
    if (offset >= 0) continue;
    offset = static_cast<int>(path_edges_.size());
    for (int e : tree.path_to(v.destination)) {
      path_edges_.push_back(e);
      path_edge_lengths_.push_back(tree.length(e));
    }
  }

  saving_.assign(static_cast<std::size_t>(n) + 1, 0.0);
  potential_term_.assign(static_cast<std::size_t>(n) + 1, 0.0);
  for (int k = 1; k <= n; ++k) {
    saving_[static_cast<std::size_t>(k)] = instance_.saving->per_metre(k);
    potential_term_[static_cast<std::size_t>(k)] = potential_term_[static_cast<std::size_t>(k) - 1] + saving(k);
  }
  best_share_.assign(static_cast<std::size_t>(n) + 1, 0.0);
  worst_share_.assign(static_cast<std::size_t>(n) + 1, 0.0);
  for (int k = 1; k <= n; ++k) {
    best_share_[static_cast<std::size_t>(k)] = k == 1 ? saving(1) : std::max(best_share(k - 1), saving(k));
    worst_share_[static_cast<std::size_t>(k)] = k == 1 ? saving(1) : std::min(worst_share(k - 1), saving(k));
    if (k > 1 && saving(k) < saving(k - 1)) saving_nondecreasing_ = false;
  }
  utility_marginal_.resize(static_cast<std::size_t>(n));
  welfare_marginal_.resize(static_cast<std::size_t>(n));
  for (int m = 0; m < n; ++m) {
    utility_marginal_[static_cast<std::size_t>(m)] = saving(m + 1);
    welfare_marginal_[static_cast<std::size_t>(m)] = welfare_term(m + 1) - welfare_term(m);
  }
  utility_marginal_max_ = *std::max_element(utility_marginal_.begin(), utility_marginal_.end());
  welfare_marginal_max_ = *std::max_element(welfare_marginal_.begin(), welfare_marginal_.end());
}

int Game::find_slot(double time) const {
  auto it = std::lower_bound(slots_.begin(), slots_.end(), time);
  return (it != slots_.end() && *it == time) ? static_cast<int>(it - slots_.begin()) : -1;
}

std::span<const int> Game::path(int i) const {
  const int node = vehicle(i).destination;
  return {path_edges_.data() + path_offset_[static_cast<std::size_t>(node)],
          static_cast<std::size_t>(network().depth(node))};
}

std::span<const double> Game::path_lengths(int i) const {
  const int node = vehicle(i).destination;
  return {path_edge_lengths_.data() + path_offset_[static_cast<std::size_t>(node)],
          static_cast<std::size_t>(network().depth(node))};
}

Profile Game::preferred_profile() const {
  Profile s(static_cast<std::size_t>(vehicle_count()));
  for (int i = 0; i < vehicle_count(); ++i) s[static_cast<std::size_t>(i)] = preferred_slot(i);
  return s;
}

void Game::check_profile(const Profile& profile) const {
  if (profile.size() != static_cast<std::size_t>(vehicle_count())) {
    throw InvalidInput("departures", "has " + std::to_string(profile.size()) + " vehicles, the game " +
                                         std::to_string(vehicle_count()));
  }
  for (int i = 0; i < vehicle_count(); ++i) {
    const int s = profile[static_cast<std::size_t>(i)];
    if (!allows(i, s)) {
      throw InvalidInput("departures." + vehicle(i).id,
                         "slot " + std::to_string(s) + " is not an action of this vehicle");
    }
  }
}

}  // namespace platoon
