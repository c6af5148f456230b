#include "solvers/exact/local_moves.hpp"

#include <algorithm>
#include <cmath>

namespace platoon {

template <class Mask>
void improve_by_local_moves(const BasicSubgame<Mask>& sub, const std::vector<double>& marginal,
                            const std::vector<double>& platoon_term, std::vector<int>& slots, StopWatch& watch) {
  const std::size_t edges = static_cast<std::size_t>(sub.edge_count);
  const int span = sub.slot_span();
  std::vector<int> load(static_cast<std::size_t>(span) * edges, 0);
  const auto at = [&](int t, int e) { return static_cast<std::size_t>(t) * edges + static_cast<std::size_t>(e); };
  std::vector<std::vector<int>> group(static_cast<std::size_t>(span));
  for (int m = 0; m < sub.size(); ++m) {
    const int t = slots[static_cast<std::size_t>(m)] - sub.first_slot;
    group[static_cast<std::size_t>(t)].push_back(m);
    for (int e : sub.paths[static_cast<std::size_t>(m)]) ++load[at(t, e)];
  }
  // What m brings to the group at slot index t (`inside`: m is counted there already).
  const auto brings = [&](int m, int t, bool inside) {
    const auto& path = sub.paths[static_cast<std::size_t>(m)];
    const auto& lengths = sub.lengths[static_cast<std::size_t>(m)];
    double gain = -sub.deviation(m, t);
    for (std::size_t j = 0; j < path.size(); ++j)
      gain += marginal[static_cast<std::size_t>(load[at(t, path[j])] - (inside ? 1 : 0))] * lengths[j];
    return gain;
  };
  const auto move = [&](int m, int from, int to) {
    for (int e : sub.paths[static_cast<std::size_t>(m)]) {
      --load[at(from, e)];
      ++load[at(to, e)];
    }
    auto& members = group[static_cast<std::size_t>(from)];
    members.erase(std::find(members.begin(), members.end(), m));
    group[static_cast<std::size_t>(to)].push_back(m);
    slots[static_cast<std::size_t>(m)] = sub.first_slot + to;
  };
  // A relative margin keeps rounding from cycling between equal profiles.
  const auto better = [&](double gain, double than, double value) {
    return gain > than + 1e-12 * std::max(1.0, std::abs(value + than));
  };
  const auto move_members = [&](double& value) {
    bool moved = false;
    for (int m = 0; m < sub.size(); ++m) {
      const int kept = slots[static_cast<std::size_t>(m)] - sub.first_slot;
      const double stays = brings(m, kept, true);
      int best = kept;
      double best_gain = 0;
      for (int t = sub.window_start(m); t <= sub.window_end(m); ++t) {
        if (t == kept) continue;
        const double gain = brings(m, t, false) - stays;
        if (better(gain, best_gain, value)) {
          best_gain = gain;
          best = t;
        }
      }
      if (best == kept) continue;
      move(m, kept, best);
      value += best_gain;
      moved = true;
    }
    return moved;
  };
  const auto move_groups = [&](double& value) {
    bool moved = false;
    for (int s = 0; s < span; ++s) {
      const std::vector<int> members = group[static_cast<std::size_t>(s)];
      if (members.empty()) continue;
      int lo = 0;
      int hi = span - 1;
      for (int m : members) {
        lo = std::max(lo, sub.window_start(m));
        hi = std::min(hi, sub.window_end(m));
      }
      int best = s;
      double best_gain = 0;
      for (int t = lo; t <= hi; ++t) {
        if (t == s) continue;
        double gain = 0;
        for (std::size_t e = 0; e < edges; ++e) {
          const int here = load[at(s, static_cast<int>(e))];
          if (here == 0) continue;
          const int there = load[at(t, static_cast<int>(e))];
          gain += (platoon_term[static_cast<std::size_t>(here) + static_cast<std::size_t>(there)] -
                   platoon_term[static_cast<std::size_t>(here)] - platoon_term[static_cast<std::size_t>(there)]) *
                  sub.edge_lengths[e];
        }
        for (int m : members) gain -= sub.deviation(m, t) - sub.deviation(m, s);
        if (better(gain, best_gain, value)) {
          best_gain = gain;
          best = t;
        }
      }
      if (best == s) continue;
      for (int m : members) move(m, s, best);
      value += best_gain;
      moved = true;
    }
    return moved;
  };
  // The objective, for the margin of `better`.
  double value = 0;
  for (int t = 0; t < span; ++t) {
    for (std::size_t e = 0; e < edges; ++e)
      value += platoon_term[static_cast<std::size_t>(load[at(t, static_cast<int>(e))])] * sub.edge_lengths[e];
  }
  for (int m = 0; m < sub.size(); ++m) value -= sub.deviation(m, slots[static_cast<std::size_t>(m)] - sub.first_slot);
  while (!watch.should_stop() && (move_members(value) || move_groups(value))) {
  }
}

template void improve_by_local_moves(const BasicSubgame<std::uint64_t>&, const std::vector<double>&,
                                     const std::vector<double>&, std::vector<int>&, StopWatch&);
template void improve_by_local_moves(const BasicSubgame<WideMask<2>>&, const std::vector<double>&,
                                     const std::vector<double>&, std::vector<int>&, StopWatch&);
template void improve_by_local_moves(const BasicSubgame<WideMask<4>>&, const std::vector<double>&,
                                     const std::vector<double>&, std::vector<int>&, StopWatch&);

}  // namespace platoon
