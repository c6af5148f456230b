#include "model/evaluation.hpp"

#include <algorithm>

namespace platoon {

Evaluation evaluate(const Game& game, const Profile& profile) {
  game.check_profile(profile);
  const int n = game.vehicle_count();
  Evaluation out;
  out.utilities.assign(static_cast<std::size_t>(n), 0.0);
  out.fuel_savings.assign(static_cast<std::size_t>(n), 0.0);

  // Group vehicles by slot (counting sort keeps file order inside each group).
  std::vector<int> start(static_cast<std::size_t>(game.slot_count()) + 1, 0);
  for (int s : profile) ++start[static_cast<std::size_t>(s) + 1];
  for (std::size_t k = 1; k < start.size(); ++k) start[k] += start[k - 1];
  std::vector<int> members(static_cast<std::size_t>(n));
  {
    std::vector<int> fill(start.begin(), start.end() - 1);
    for (int i = 0; i < n; ++i) members[static_cast<std::size_t>(fill[static_cast<std::size_t>(profile[i])]++)] = i;
  }

  std::vector<int> count(static_cast<std::size_t>(game.network().edge_count()), 0);
  std::vector<int> touched;
  int alone_first_edge = 0;
  for (int slot = 0; slot < game.slot_count(); ++slot) {
    const int begin = start[static_cast<std::size_t>(slot)];
    const int end = start[static_cast<std::size_t>(slot) + 1];
    if (begin == end) continue;
    touched.clear();
    for (int k = begin; k < end; ++k) {
      for (int e : game.path(members[static_cast<std::size_t>(k)])) {
        if (count[static_cast<std::size_t>(e)]++ == 0) touched.push_back(e);
      }
    }
    for (int k = begin; k < end; ++k) {
      const int i = members[static_cast<std::size_t>(k)];
      double fuel = 0;
      for (int e : game.path(i)) fuel += game.saving(count[static_cast<std::size_t>(e)]) * game.edge_length(e);
      const double beta = game.deviation(i, slot);
      out.fuel_savings[static_cast<std::size_t>(i)] = fuel;
      out.utilities[static_cast<std::size_t>(i)] = fuel - beta;
      out.fuel_saving += fuel;
      out.deviation_cost += beta;
      if (count[static_cast<std::size_t>(game.path(i).front())] == 1) ++alone_first_edge;
    }
    std::sort(touched.begin(), touched.end());
    if (end - begin >= 2) {
      Platoon platoon;
      platoon.slot = slot;
      platoon.vehicles.assign(members.begin() + begin, members.begin() + end);
      for (int e : touched) platoon.edges.push_back({e, count[static_cast<std::size_t>(e)]});
      out.platoons.push_back(std::move(platoon));
    }
    for (int e : touched) {
      out.potential += game.potential_term(count[static_cast<std::size_t>(e)]) * game.edge_length(e);
      count[static_cast<std::size_t>(e)] = 0;
    }
  }
  out.potential -= out.deviation_cost;
  out.welfare = out.fuel_saving - out.deviation_cost;
  out.non_platooning_share = static_cast<double>(alone_first_edge) / n;
  return out;
}

std::vector<int> others_on_path(const Game& game, const Profile& profile, int i, int slot) {
  std::vector<int> others;
  for (int e : game.path(i)) {
    int count = 0;
    for (int j = 0; j < game.vehicle_count(); ++j) {
      if (j != i && profile[static_cast<std::size_t>(j)] == slot &&
          game.network().on_path(e, game.vehicle(j).destination)) {
        ++count;
      }
    }
    others.push_back(count);
  }
  return others;
}

double plain_value(const Game& game, const Profile& profile, int i, int slot, Objective objective) {
  const std::vector<double>& h = game.marginals(objective);
  const auto path = game.path(i);
  const std::vector<int> others = others_on_path(game, profile, i, slot);
  double value = 0;
  for (std::size_t e = 0; e < path.size(); ++e) {
    value += h[static_cast<std::size_t>(others[e])] * game.edge_length(path[e]);
  }
  return value - game.deviation(i, slot);
}

Improvement plain_best_response(const Game& game, const Profile& profile, int i, Objective objective) {
  const int current = profile[static_cast<std::size_t>(i)];
  std::vector<double> values;
  double best = plain_value(game, profile, i, current, objective);
  const double now = best;
  for (int t = game.first_slot(i); t <= game.last_slot(i); ++t) {
    values.push_back(t == current ? now : plain_value(game, profile, i, t, objective));
    best = std::max(best, values.back());
  }
  if (best <= now + kTolerance) return {i, current, 0.0};
  for (int t = game.first_slot(i);; ++t) {
    const double v = values[static_cast<std::size_t>(t - game.first_slot(i))];
    if (v >= best - kTolerance) return {i, t, v - now};
  }
}

}  // namespace platoon
