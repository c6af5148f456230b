#include "model/subgames.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>
#include <utility>

#include "model/number_text.hpp"

namespace platoon {

std::vector<std::vector<int>> independent_subgames(const Game& game) {
  return independent_subgames(game, action_ranges(game));
}

std::vector<std::vector<int>> independent_subgames(const Game& game, const std::vector<SlotRange>& windows) {
  const auto first = [&](int i) { return windows[static_cast<std::size_t>(i)].first; };
  const auto last = [&](int i) { return windows[static_cast<std::size_t>(i)].last; };
  const int n = game.vehicle_count();
  std::vector<int> order(static_cast<std::size_t>(n));
  std::iota(order.begin(), order.end(), 0);
  // Within one branch out of the origin, sorted by first slot, a vehicle joins the running
  // group while its window starts before the group's windows end.
  std::sort(order.begin(), order.end(), [&](int a, int b) {
    if (game.root_branch(a) != game.root_branch(b)) return game.root_branch(a) < game.root_branch(b);
    if (first(a) != first(b)) return first(a) < first(b);
    return a < b;
  });
  std::vector<std::vector<int>> groups;
  int branch = -1;
  int reach = -1;
  for (int i : order) {
    if (groups.empty() || game.root_branch(i) != branch || first(i) > reach) {
      groups.emplace_back();
      branch = game.root_branch(i);
      reach = -1;
    }
    groups.back().push_back(i);
    reach = std::max(reach, last(i));
  }
  for (auto& g : groups) std::sort(g.begin(), g.end());
  std::sort(groups.begin(), groups.end(), [](const auto& a, const auto& b) { return a.front() < b.front(); });
  return groups;
}

}  // namespace platoon

namespace platoon {

namespace {

/// Members by first slot, then by index.
std::vector<int> by_first_slot(const std::vector<SlotRange>& windows) {
  std::vector<int> order(windows.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    return windows[static_cast<std::size_t>(a)].first < windows[static_cast<std::size_t>(b)].first;
  });
  return order;
}

/// Interval colouring in order of first slot: each member takes the lowest lane whose
/// last member's window has closed, which uses exactly the frontier's width of lanes.
std::vector<int> assign_lanes(const std::vector<SlotRange>& windows, const std::vector<int>& order, int& width) {
  std::vector<int> lane(windows.size(), -1);
  std::vector<int> lane_last;  // per lane, the last slot of its current member
  width = 0;
  for (int m : order) {
    const int first = windows[static_cast<std::size_t>(m)].first;
    int chosen = -1;
    for (std::size_t l = 0; l < lane_last.size() && chosen < 0; ++l) {
      if (lane_last[l] < first) chosen = static_cast<int>(l);
    }
    if (chosen < 0) {
      chosen = static_cast<int>(lane_last.size());
      lane_last.push_back(0);
    }
    lane_last[static_cast<std::size_t>(chosen)] = windows[static_cast<std::size_t>(m)].last;
    lane[static_cast<std::size_t>(m)] = chosen;
  }
  width = static_cast<int>(lane_last.size());
  return lane;
}

}  // namespace

std::vector<SlotRange> action_ranges(const Game& game, const std::vector<int>& members) {
  std::vector<SlotRange> out;
  out.reserve(members.size());
  for (int i : members) out.push_back({game.first_slot(i), game.last_slot(i)});
  return out;
}

std::vector<SlotRange> windows_of(const std::vector<SlotRange>& windows, const std::vector<int>& members) {
  std::vector<SlotRange> out;
  out.reserve(members.size());
  for (int i : members) out.push_back(windows[static_cast<std::size_t>(i)]);
  return out;
}

std::vector<SlotRange> admissible_windows(const Game& game, Objective objective) {
  const int n = game.vehicle_count();
  const int slots = game.slot_count();
  const int edges = game.network().edge_count();
  const std::vector<double>& h = game.marginals(objective);  // h[m]: what the (m+1)-th user brings
  // most[c], least[c]: the largest and least h[m] over m < c (c users at most, the vehicle one of them).
  std::vector<double> most(static_cast<std::size_t>(n) + 1, -1e308), least(static_cast<std::size_t>(n) + 1, 1e308);
  for (int c = 1; c <= n; ++c) {
    const auto at = static_cast<std::size_t>(c);
    most[at] = std::max(most[at - 1], h[at - 1]);
    least[at] = std::min(least[at - 1], h[at - 1]);
  }
  std::vector<SlotRange> windows = action_ranges(game);
  // users[s * edges + e]: vehicles whose windows hold slot s and use edge e.
  std::vector<int> users;
  std::vector<double> low, high;
  for (bool changed = true; changed;) {
    changed = false;
    users.assign((static_cast<std::size_t>(slots) + 1) * static_cast<std::size_t>(edges), 0);
    const auto cell = [&](int s, int e) {
      return static_cast<std::size_t>(s) * static_cast<std::size_t>(edges) + static_cast<std::size_t>(e);
    };
    for (int i = 0; i < n; ++i) {
      for (int e : game.path(i)) {
        ++users[cell(windows[static_cast<std::size_t>(i)].first, e)];
        --users[cell(windows[static_cast<std::size_t>(i)].last + 1, e)];
      }
    }
    for (int s = 1; s < slots; ++s) {
      for (int e = 0; e < edges; ++e) users[cell(s, e)] += users[cell(s - 1, e)];
    }
    for (int i = 0; i < n; ++i) {
      SlotRange& w = windows[static_cast<std::size_t>(i)];
      const auto path = game.path(i);
      const auto lengths = game.path_lengths(i);
      low.clear();
      high.clear();
      double floor = -1e308;
      for (int s = w.first; s <= w.last; ++s) {
        const double beta = game.deviation(i, s);
        double lo = -beta, hi = -beta;
        for (std::size_t q = 0; q < path.size(); ++q) {
          const auto c = static_cast<std::size_t>(users[cell(s, path[q])]);
          lo += least[c] * lengths[q];
          hi += most[c] * lengths[q];
        }
        low.push_back(lo);
        high.push_back(hi);
        floor = std::max(floor, lo);
      }
      const double margin = kTolerance + 1e-9 * std::max(1.0, std::abs(floor));
      int kept_first = w.last + 1, kept_last = w.first - 1;
      for (int s = w.first; s <= w.last; ++s) {
        const double hi = high[static_cast<std::size_t>(s - w.first)];
        if (hi < floor - margin - 1e-9 * std::abs(hi)) continue;
        kept_first = std::min(kept_first, s);
        kept_last = std::max(kept_last, s);
      }
      // The slot of max L always stays (U >= L there); only NaN could empty a window.
      if (kept_first > kept_last) continue;
      if (kept_first != w.first || kept_last != w.last) {
        w = {kept_first, kept_last};
        changed = true;
      }
    }
  }
  return windows;
}

std::vector<SlotRange> action_ranges(const Game& game) {
  std::vector<SlotRange> out;
  out.reserve(static_cast<std::size_t>(game.vehicle_count()));
  for (int i = 0; i < game.vehicle_count(); ++i) out.push_back({game.first_slot(i), game.last_slot(i)});
  return out;
}

FrontierWidth frontier_width(const Game& game, const std::vector<int>& members) {
  return frontier_width(action_ranges(game, members));
}

FrontierWidth frontier_width(const std::vector<SlotRange>& windows) {
  // +1 where a window opens, -1 after it closes; the running sum is the frontier.
  std::vector<std::pair<int, int>> events;
  events.reserve(2 * windows.size());
  for (const SlotRange& w : windows) {
    events.emplace_back(w.first, 1);
    events.emplace_back(w.last + 1, -1);
  }
  std::sort(events.begin(), events.end());
  FrontierWidth out;
  int open = 0;
  for (const auto& [slot, change] : events) {
    open += change;
    if (open > out.width) out = {open, slot};
  }
  return out;
}

std::string frontier_message(const Game& game, std::size_t members, const FrontierWidth& width, int cap) {
  return "a sub-game of " + std::to_string(members) + " vehicles has " + std::to_string(width.width) +
         " windows open at once (at t = " + shortest_text(game.slot_time(width.slot)) +
         " s), more than the exact search's frontier of " + std::to_string(cap);
}

Subgame make_subgame(const Game& game, const std::vector<int>& members, bool recycle) {
  return make_subgame(game, members, recycle, action_ranges(game, members));
}

Subgame make_subgame(const Game& game, const std::vector<int>& members, bool recycle,
                     const std::vector<SlotRange>& windows) {
  return make_subgame_of<std::uint64_t>(game, members, recycle, windows);
}

template <class Mask>
BasicSubgame<Mask> make_subgame_of(const Game& game, const std::vector<int>& members, bool recycle,
                                   const std::vector<SlotRange>& windows) {
  BasicSubgame<Mask> sub;
  sub.vehicles = members;
  sub.first_slot = game.slot_count();
  for (const SlotRange& w : windows) {
    sub.first_slot = std::min(sub.first_slot, w.first);
    sub.last_slot = std::max(sub.last_slot, w.last);
  }
  const std::size_t n = members.size();
  const std::size_t span = static_cast<std::size_t>(sub.slot_span());
  sub.by_start = by_first_slot(windows);
  sub.recycled = recycle || n > static_cast<std::size_t>(kMaxSubgameVehicles);
  if (sub.recycled) {
    sub.lane = assign_lanes(windows, sub.by_start, sub.width);
  } else {
    sub.lane.resize(n);
    std::iota(sub.lane.begin(), sub.lane.end(), 0);
    sub.width = static_cast<int>(n);
  }
  if (sub.width > kLanesOf<Mask>) throw std::logic_error("make_subgame: frontier wider than the mask's lanes");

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
  const std::size_t edges = static_cast<std::size_t>(sub.edge_count);
  if (!sub.recycled) {
    sub.users.assign(edges, Mask{});
    for (std::size_t k = 0; k < n; ++k) {
      for (int e : sub.paths[k]) sub.users[static_cast<std::size_t>(e)] |= lane_bit<Mask>(static_cast<int>(k));
    }
  }
  sub.starts.assign(span, Mask{});
  sub.ends.assign(span, Mask{});
  sub.in_window.assign(span, Mask{});
  sub.lane_member.assign(span * static_cast<std::size_t>(sub.width), -1);
  sub.slot_users.assign(span * edges, Mask{});
  std::vector<std::vector<int>> present(span);
  for (std::size_t k = 0; k < n; ++k) {
    const int i = members[k];
    const int lo = windows[k].first - sub.first_slot;
    const int hi = windows[k].last - sub.first_slot;
    const Mask bit = lane_bit<Mask>(sub.lane[k]);
    sub.all |= bit;
    sub.window_first.push_back(lo);
    sub.window_last.push_back(hi);
    sub.starts[static_cast<std::size_t>(lo)] |= bit;
    sub.ends[static_cast<std::size_t>(hi)] |= bit;
    sub.deviation_offset.push_back(static_cast<int>(sub.deviations.size()) - lo);
    for (int t = lo; t <= hi; ++t) {
      const std::size_t at = static_cast<std::size_t>(t);
      sub.deviations.push_back(game.deviation(i, sub.first_slot + t));
      sub.in_window[at] |= bit;
      sub.lane_member[at * static_cast<std::size_t>(sub.width) + static_cast<std::size_t>(sub.lane[k])] =
          static_cast<int>(k);
      for (int e : sub.paths[k]) sub.slot_users[at * edges + static_cast<std::size_t>(e)] |= bit;
      present[at].push_back(static_cast<int>(k));
    }
  }
  sub.present_offset.push_back(0);
  for (std::size_t t = 0; t < span; ++t) {
    std::sort(present[t].begin(), present[t].end(), [&](int a, int b) {
      return sub.lane[static_cast<std::size_t>(a)] < sub.lane[static_cast<std::size_t>(b)];
    });
    sub.present_members.insert(sub.present_members.end(), present[t].begin(), present[t].end());
    sub.present_offset.push_back(static_cast<int>(sub.present_members.size()));
  }
  for (std::size_t k = 0; k < n; ++k) {
    sub.least_cost_offset.push_back(sub.least_costs.size());
    const int lo = sub.window_first[k];
    const int hi = sub.window_last[k];
    std::vector<double> row(static_cast<std::size_t>(hi - lo + 2), 1e308);
    double least = 1e308;
    for (int t = hi; t >= lo; --t) {
      least = std::min(least, sub.deviation(static_cast<int>(k), t));
      row[static_cast<std::size_t>(t - lo)] = least;
    }
    sub.least_costs.insert(sub.least_costs.end(), row.begin(), row.end());
  }
  // Members not yet on a lane, per slot: those whose first slot comes later.
  sub.later_user_counts.assign(span * edges, 0);
  sub.later_costs.assign(span, 0.0);
  sub.later_begin.assign(span, static_cast<int>(n));
  std::size_t next = n;  // by_start[next..] open after slot t
  std::vector<int> counts(edges, 0);
  double cost = 0;
  for (std::size_t t = span; t-- > 0;) {
    while (next > 0 && sub.window_first[static_cast<std::size_t>(sub.by_start[next - 1])] > static_cast<int>(t)) {
      const std::size_t m = static_cast<std::size_t>(sub.by_start[--next]);
      for (int e : sub.paths[m]) ++counts[static_cast<std::size_t>(e)];
      cost += sub.least_cost(static_cast<int>(m), 0);
    }
    std::copy(counts.begin(), counts.end(), sub.later_user_counts.begin() + static_cast<std::ptrdiff_t>(t * edges));
    sub.later_costs[t] = cost;
    sub.later_begin[t] = static_cast<int>(next);
  }
  sub.edge_lengths.assign(edges, 0.0);
  for (std::size_t k = 0; k < sub.paths.size(); ++k) {
    for (std::size_t j = 0; j < sub.paths[k].size(); ++j) {
      sub.edge_lengths[static_cast<std::size_t>(sub.paths[k][j])] = sub.lengths[k][j];
    }
  }
  return sub;
}

template BasicSubgame<std::uint64_t> make_subgame_of(const Game&, const std::vector<int>&, bool,
                                                     const std::vector<SlotRange>&);
template BasicSubgame<WideMask<2>> make_subgame_of(const Game&, const std::vector<int>&, bool,
                                                   const std::vector<SlotRange>&);
template BasicSubgame<WideMask<4>> make_subgame_of(const Game&, const std::vector<int>&, bool,
                                                   const std::vector<SlotRange>&);

std::string subgame_size_message(std::size_t members) {
  return "a sub-game of " + std::to_string(members) + " vehicles exceeds the exact search's " +
         std::to_string(kMaxSubgameVehicles);
}

}  // namespace platoon
