#include "solvers/exact/lagrangian.hpp"

#include <algorithm>
#include <span>

namespace platoon {

/// Steps without a better bound before the step size halves. Measured on 100 trucks in
/// alpha 1,500 (max Phi, 300 steps): with 5 the steps shrink to nothing early and the bound
/// stays 0.19 % (seed 1) and 0.56 % (seed 4) above the optimum, neither proven in 60 s;
/// with 40 it ends 0.098 % and 0.073 % above, proven in 3.3 and 7.3 s. 10 left four of the
/// five slowest W and Phi solves unproven, 80 was the same as 40.
constexpr int kPatience = 40;

template <class Mask>
SlotRelaxation<Mask>::SlotRelaxation(const BasicSubgame<Mask>& sub, const std::vector<double>& platoon_term,
                                     StopWatch& watch)
    : sub_(sub), term_(platoon_term), watch_(watch) {
  const std::size_t edges = static_cast<std::size_t>(sub.edge_count);
  // Index `edges` is a virtual edge above the origin: its children are the first edges.
  parent_.assign(edges, -1);
  children_.assign(edges + 1, {});
  lengths_.assign(edges + 1, 0.0);
  for (int m = 0; m < sub.size(); ++m) {
    const auto& path = sub.paths[static_cast<std::size_t>(m)];
    for (std::size_t j = 0; j < path.size(); ++j) {
      const std::size_t e = static_cast<std::size_t>(path[j]);
      parent_[e] = j == 0 ? -1 : path[j - 1];
      lengths_[e] = sub.lengths[static_cast<std::size_t>(m)][j];
    }
    end_edge_.push_back(path.empty() ? static_cast<int>(edges) : path.back());
  }
  for (std::size_t e = 0; e < edges; ++e) {
    children_[parent_[e] < 0 ? edges : static_cast<std::size_t>(parent_[e])].push_back(static_cast<int>(e));
  }
  later_prices_.assign(static_cast<std::size_t>(sub.slot_span()), 0.0);
  best_.assign(edges + 1, {});
  own_order_.assign(edges + 1, {});
  split_.assign(edges + 1, {});
  prices_.assign(static_cast<std::size_t>(sub.size()), 0.0);
  best_prices_ = prices_;
  best_suffix_.assign(static_cast<std::size_t>(sub.slot_span()) + 1, 1e308);
  best_suffix_.back() = 0;
}

template <class Mask>
void SlotRelaxation<Mask>::gather(int t, Mask allowed) {
  for (auto& own : own_order_) own.clear();
  // After the steps the prices are fixed, so each slot's members are sorted once.
  sorted_ = !by_cost_.empty();
  for (int m : sorted_ ? std::span<const int>(by_cost_[static_cast<std::size_t>(t)]) : sub_.present(t)) {
    const std::size_t k = static_cast<std::size_t>(m);
    if (has_lane(allowed, sub_.lane[k]))
      own_order_[static_cast<std::size_t>(end_edge_[k])].emplace_back(sub_.deviation(m, t) + prices_[k], m);
  }
}

template <class Mask>
void SlotRelaxation<Mask>::solve_edge(int e, bool record) {
  const std::size_t at = static_cast<std::size_t>(e);
  std::vector<std::pair<double, int>>& own = own_order_[at];
  // By cost, ties by member: the costs were taken once by gather.
  if (!sorted_) std::sort(own.begin(), own.end());
  // The buffers are kept between calls: this runs millions of times inside the choices.
  std::vector<double>& current = current_;
  current.assign(own.size() + 1, 0.0);
  for (std::size_t j = 0; j < own.size(); ++j) current[j + 1] = current[j] - own[j].first;
  if (record) split_[at].resize(children_[at].size());
  for (std::size_t c = 0; c < children_[at].size(); ++c) {
    const std::vector<double>& child = best_[static_cast<std::size_t>(children_[at][c])];
    std::vector<double>& merged = merged_;
    merged.assign(current.size() + child.size() - 1, -1e308);
    if (record) {
      std::vector<int>& from_child = split_[at][c];
      from_child.assign(merged.size(), 0);
      for (std::size_t a = 0; a < current.size(); ++a) {
        for (std::size_t b = 0; b < child.size(); ++b) {
          const double v = current[a] + child[b];
          if (v > merged[a + b]) {
            merged[a + b] = v;
            from_child[a + b] = static_cast<int>(b);
          }
        }
      }
    } else {
      for (std::size_t a = 0; a < current.size(); ++a) {
        for (std::size_t b = 0; b < child.size(); ++b) merged[a + b] = std::max(merged[a + b], current[a] + child[b]);
      }
    }
    std::swap(current, merged);
  }
  const std::size_t base = offsets_ != nullptr && e < sub_.edge_count ? static_cast<std::size_t>((*offsets_)[at]) : 0;
  for (std::size_t j = 0; j < current.size(); ++j) current[j] += (term_[base + j] - term_[base]) * lengths_[at];
  best_[at].assign(current.begin(), current.end());
}

template <class Mask>
void SlotRelaxation<Mask>::take(int e, int count, Mask& chosen) const {
  // An explicit stack: paths in a deep tree are long.
  std::vector<std::pair<int, int>> stack{{e, count}};
  while (!stack.empty()) {
    auto [edge, n] = stack.back();
    stack.pop_back();
    const std::size_t at = static_cast<std::size_t>(edge);
    for (std::size_t c = children_[at].size(); c-- > 0;) {
      const int from_child = split_[at][c][static_cast<std::size_t>(n)];
      if (from_child > 0) stack.emplace_back(children_[at][c], from_child);
      n -= from_child;
    }
    for (int j = 0; j < n; ++j)
      chosen |= lane_bit<Mask>(sub_.lane[static_cast<std::size_t>(own_order_[at][static_cast<std::size_t>(j)].second)]);
  }
}

template <class Mask>
double SlotRelaxation<Mask>::solve_slot(int t, Mask& chosen) {
  // A parent's id is below its children's (ids follow the paths from the origin).
  gather(t, sub_.in_window[static_cast<std::size_t>(t)]);
  for (int e = sub_.edge_count - 1; e >= 0; --e) solve_edge(e, true);
  solve_edge(sub_.edge_count, true);
  const std::vector<double>& top = best_[static_cast<std::size_t>(sub_.edge_count)];
  const auto best = std::max_element(top.begin(), top.end());
  chosen = Mask{};
  take(sub_.edge_count, static_cast<int>(best - top.begin()), chosen);
  return *best;
}

template <class Mask>
void SlotRelaxation<Mask>::optimise(double target, int iterations,
                                    const std::function<double(const std::vector<int>&)>& repair) {
  const std::size_t span = static_cast<std::size_t>(sub_.slot_span());
  const std::size_t n = static_cast<std::size_t>(sub_.size());
  std::vector<double> suffix(span + 1, 0.0);
  std::vector<int> times_chosen(n);
  std::vector<int> slot_of(n);
  double theta = 1.0;
  int stale = 0;
  by_cost_.clear();  // the prices move again
  for (int it = 0; it < iterations && !watch_.should_stop(); ++it) {
    std::fill(times_chosen.begin(), times_chosen.end(), 0);
    std::fill(slot_of.begin(), slot_of.end(), -1);
    for (std::size_t t = span; t-- > 0;) {
      Mask chosen{};
      suffix[t] = suffix[t + 1] + solve_slot(static_cast<int>(t), chosen);
      for (int lane : lanes_of(chosen)) {
        const std::size_t m = static_cast<std::size_t>(sub_.member_at(static_cast<int>(t), lane));
        if (times_chosen[m]++ == 0) slot_of[m] = static_cast<int>(t);
      }
    }
    target = std::max(target, repair(slot_of));
    double total = suffix[0];
    for (double p : prices_) total += p;
    if (total < best_total_) {
      best_total_ = total;
      best_prices_ = prices_;
      best_suffix_ = suffix;
      stale = 0;
    } else if (++stale >= kPatience) {
      theta /= 2;
      stale = 0;
    }
    double norm = 0;
    for (int c : times_chosen) norm += static_cast<double>((1 - c) * (1 - c));
    // Every member chosen exactly once: the relaxed solution is a profile, the bound exact.
    if (norm == 0 || best_total_ <= target || theta < 1e-6) break;
    const double step = theta * (total - target) / norm;
    for (std::size_t m = 0; m < n; ++m) prices_[m] -= step * static_cast<double>(1 - times_chosen[m]);
  }
  // What is solved from now on (forced_increment) is solved at the best prices.
  prices_ = best_prices_;
  by_cost_.assign(span, {});
  std::vector<std::pair<double, int>> ranked;
  for (std::size_t t = 0; t < span; ++t) {
    const int k = static_cast<int>(t);
    ranked.clear();
    for (int m : sub_.present(k)) ranked.emplace_back(sub_.deviation(m, k) + prices_[static_cast<std::size_t>(m)], m);
    // The order solve_edge sorts in during the steps: by cost, ties by member.
    std::sort(ranked.begin(), ranked.end());
    for (const auto& [cost, m] : ranked) by_cost_[t].push_back(m);
  }
  // The members not yet on a lane at slot t are by_start's tail: their prices, summed.
  double later = 0;
  std::size_t next = best_prices_.size();
  for (std::size_t t = span; t-- > 0;) {
    for (; next > static_cast<std::size_t>(sub_.later_from(static_cast<int>(t))); --next)
      later += best_prices_[static_cast<std::size_t>(sub_.by_start[next - 1])];
    later_prices_[t] = later;
  }
}

template <class Mask>
double SlotRelaxation<Mask>::forced_increment(int t, Mask optional, const std::vector<int>& counts) {
  offsets_ = &counts;
  gather(t, optional);
  for (int e = sub_.edge_count - 1; e >= 0; --e) {
    if (any(sub_.users_at(t, e) & optional)) {
      solve_edge(e, false);
    } else {
      best_[static_cast<std::size_t>(e)].assign(1, 0.0);
    }
  }
  solve_edge(sub_.edge_count, false);
  offsets_ = nullptr;
  const std::vector<double>& top = best_[static_cast<std::size_t>(sub_.edge_count)];
  return *std::max_element(top.begin(), top.end());
}

template <class Mask>
double SlotRelaxation<Mask>::bound(int k, Mask remaining) const {
  double total = slots_from(k) + later_prices_[static_cast<std::size_t>(k)];
  for (int lane : lanes_of(remaining)) total += price(sub_.member_at(k, lane));
  return total;
}

template <class Mask>
double SlotRelaxation<Mask>::total_bound() const {
  double total = slots_from(0);
  for (double p : best_prices_) total += p;
  return total;
}

template class SlotRelaxation<std::uint64_t>;
template class SlotRelaxation<WideMask<2>>;
template class SlotRelaxation<WideMask<4>>;

}  // namespace platoon
