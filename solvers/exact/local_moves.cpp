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
  // Who each slot's loads matter to: the members whose windows hold it. A move changes
  // the loads of two slots only, so after it only those members (and the groups they are
  // in) are looked at again; a pass over the whole chain per move made these moves most
  // of a 10,000-truck solve's time.
  std::vector<std::size_t> reach_start(static_cast<std::size_t>(span) + 1, 0);
  for (int m = 0; m < sub.size(); ++m)
    for (int t = sub.window_start(m); t <= sub.window_end(m); ++t) ++reach_start[static_cast<std::size_t>(t) + 1];
  for (std::size_t t = 0; t < static_cast<std::size_t>(span); ++t) reach_start[t + 1] += reach_start[t];
  std::vector<int> reach(reach_start.back());
  {
    std::vector<std::size_t> fill(reach_start.begin(), reach_start.end() - 1);
    for (int m = 0; m < sub.size(); ++m)
      for (int t = sub.window_start(m); t <= sub.window_end(m); ++t) reach[fill[static_cast<std::size_t>(t)]++] = m;
  }
  // Members to look at again, first in first out: at first every one.
  std::vector<int> queue(static_cast<std::size_t>(sub.size()));
  for (std::size_t m = 0; m < queue.size(); ++m) queue[m] = static_cast<int>(m);
  std::size_t head = 0;
  std::vector<char> queued(static_cast<std::size_t>(sub.size()), 1);
  std::vector<char> slot_dirty(static_cast<std::size_t>(span), 1);
  // The loads at slot index t changed: every member that could move there or away from
  // there, and the group each is in, may have a new best move.
  const auto touch = [&](int t) {
    for (std::size_t j = reach_start[static_cast<std::size_t>(t)]; j < reach_start[static_cast<std::size_t>(t) + 1];
         ++j) {
      const int m = reach[j];
      slot_dirty[static_cast<std::size_t>(slots[static_cast<std::size_t>(m)] - sub.first_slot)] = 1;
      if (queued[static_cast<std::size_t>(m)] != 0) continue;
      queued[static_cast<std::size_t>(m)] = 1;
      queue.push_back(m);
    }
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
  // A relative margin keeps rounding from cycling between equal profiles (the best move
  // is found first, the margin asked of it once).
  const auto better = [&](double gain, double than, double value) {
    return gain > than + 1e-12 * std::max(1.0, std::abs(value + than));
  };
  // One member to the slot of its window that gains most, if any does.
  const auto move_member = [&](int m, double& value) {
    const int kept = slots[static_cast<std::size_t>(m)] - sub.first_slot;
    const double stays = brings(m, kept, true);
    int best = kept;
    double best_gain = 0;
    for (int t = sub.window_start(m); t <= sub.window_end(m); ++t) {
      if (t == kept) continue;
      const double gain = brings(m, t, false) - stays;
      if (gain > best_gain) {
        best_gain = gain;
        best = t;
      }
    }
    if (best == kept || !better(best_gain, 0, value)) return;
    move(m, kept, best);
    value += best_gain;
    touch(kept);
    touch(best);
  };
  // The whole group at slot index s to the slot all its members allow that gains most.
  const auto move_group = [&](int s, double& value) {
    const std::vector<int> members = group[static_cast<std::size_t>(s)];
    if (members.empty()) return;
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
      if (gain > best_gain) {
        best_gain = gain;
        best = t;
      }
    }
    if (best == s || !better(best_gain, 0, value)) return;
    for (int m : members) move(m, s, best);
    value += best_gain;
    touch(s);
    touch(best);
  };
  // The objective, for the margin of `better`.
  double value = 0;
  for (int t = 0; t < span; ++t) {
    for (std::size_t e = 0; e < edges; ++e)
      value += platoon_term[static_cast<std::size_t>(load[at(t, static_cast<int>(e))])] * sub.edge_lengths[e];
  }
  for (int m = 0; m < sub.size(); ++m) value -= sub.deviation(m, slots[static_cast<std::size_t>(m)] - sub.first_slot);
  // Single moves until none gains, then the groups that may have a gainful move (each
  // looked at once per round), until neither kind gains.
  for (;;) {
    while (head < queue.size()) {
      if ((head & 255) == 0 && watch.should_stop()) return;
      const int m = queue[head++];
      queued[static_cast<std::size_t>(m)] = 0;
      move_member(m, value);
      if (head == queue.size()) {
        queue.clear();
        head = 0;
      }
    }
    for (int s = 0; s < span; ++s) {
      if (slot_dirty[static_cast<std::size_t>(s)] == 0) continue;
      slot_dirty[static_cast<std::size_t>(s)] = 0;
      move_group(s, value);
    }
    // A group move queues its members' neighbours; none moved: neither kind gains.
    if (queue.empty() && std::none_of(slot_dirty.begin(), slot_dirty.end(), [](char d) { return d != 0; })) return;
    if (watch.should_stop()) return;
  }
}

template void improve_by_local_moves(const BasicSubgame<std::uint64_t>&, const std::vector<double>&,
                                     const std::vector<double>&, std::vector<int>&, StopWatch&);
template void improve_by_local_moves(const BasicSubgame<WideMask<2>>&, const std::vector<double>&,
                                     const std::vector<double>&, std::vector<int>&, StopWatch&);
template void improve_by_local_moves(const BasicSubgame<WideMask<4>>&, const std::vector<double>&,
                                     const std::vector<double>&, std::vector<int>&, StopWatch&);

}  // namespace platoon
