#include "solvers/fleet/fleet_response.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <unordered_map>

#include "solvers/exact/state_table.hpp"

namespace platoon {
namespace {

/// Table growths below this many bytes do not ask the watch about memory (reading the
/// resident size costs more than a small program).
constexpr std::size_t kAskMemoryFrom = std::size_t{1} << 20;
/// Subgradient steps for the relaxation's prices.
constexpr int kPriceIterations = 200;

/// The best way to reach one set of trucks still waiting after a slot.
struct Reached {
  double value;
  std::uint64_t previous;
  std::uint64_t chosen;
};

/// A truck's slots in the program, as indices from the fleet's first slot (inclusive).
struct Range {
  int first, last;
};

/// The fleet's problem with the others fixed. Slot t's group G is worth
/// sum_e m_G(e) f(m_G(e) + o(e, t)) d(e) - sum_{i in G} beta_i(t), o the others' count
/// there; a truck joining m of its fleet-mates on e adds (m+1) f(m+1+o) - m f(m+o) per
/// metre, so a group's worth is the sum of what its trucks add, in any order.
class FleetProgram {
 public:
  /// `backward`: the program runs over the slots from the last to the first (slot index t
  /// is the fleet's (span - 1 - t)-th slot), so its layers hold the best completions of the
  /// forward program's states.
  FleetProgram(const Game& game, const GameState& state, const std::vector<int>& members, bool backward)
      : game_(game), members_(members), k_(static_cast<int>(members.size())), backward_(backward) {
    first_ = game.first_slot(members.front());
    int last = game.last_slot(members.front());
    for (int i : members) {
      first_ = std::min(first_, game.first_slot(i));
      last = std::max(last, game.last_slot(i));
    }
    span_ = last - first_ + 1;
    std::unordered_map<int, int> local_edge;
    paths_.resize(members.size());
    lengths_.resize(members.size());
    for (std::size_t j = 0; j < members.size(); ++j) {
      const auto path = game.path(members[j]);
      const auto lengths = game.path_lengths(members[j]);
      for (std::size_t q = 0; q < path.size(); ++q) {
        auto [it, fresh] = local_edge.try_emplace(path[q], static_cast<int>(global_edge_.size()));
        if (fresh) {
          global_edge_.push_back(path[q]);
          users_.push_back(0);
          edge_length_.push_back(lengths[q]);
        }
        paths_[j].push_back(it->second);
        lengths_[j].push_back(lengths[q]);
        ++users_[static_cast<std::size_t>(it->second)];
      }
    }
    edges_ = static_cast<int>(global_edge_.size());
    // The fleet's part of the tree: each edge's parent (the edge before it on a path) and
    // the trucks whose path ends on it.
    parent_.assign(static_cast<std::size_t>(edges_), -1);
    ending_.assign(static_cast<std::size_t>(edges_), {});
    children_.assign(static_cast<std::size_t>(edges_), {});
    for (std::size_t j = 0; j < members.size(); ++j) {
      for (std::size_t q = 1; q < paths_[j].size(); ++q)
        parent_[static_cast<std::size_t>(paths_[j][q])] = paths_[j][q - 1];
      ending_[static_cast<std::size_t>(paths_[j].back())].push_back(static_cast<int>(j));
    }
    for (int e = 0; e < edges_; ++e) {
      if (parent_[static_cast<std::size_t>(e)] < 0) {
        roots_.push_back(e);
      } else {
        children_[static_cast<std::size_t>(parent_[static_cast<std::size_t>(e)])].push_back(e);
      }
    }
    // The others' counts: the state's minus the fleet's own trucks where they stand now.
    others_.assign(static_cast<std::size_t>(span_) * static_cast<std::size_t>(edges_), 0);
    for (int t = 0; t < span_; ++t) {
      for (int e = 0; e < edges_; ++e)
        others_[cell(t, e)] = state.count(slot(t), global_edge_[static_cast<std::size_t>(e)]);
    }
    for (std::size_t j = 0; j < members.size(); ++j) {
      const int t = local(state.slot_of(members[j]));
      for (int e : paths_[j]) --others_[cell(t, e)];
    }
    counts_.assign(static_cast<std::size_t>(edges_), 0);
    // beta of each member over its window, tabulated: the programs read it in their inner loops.
    beta_.assign(static_cast<std::size_t>(k_) * static_cast<std::size_t>(span_), 0.0);
    for (int j = 0; j < k_; ++j) {
      const Range w = window(j);
      for (int t = w.first; t <= w.last; ++t)
        beta_[static_cast<std::size_t>(j) * static_cast<std::size_t>(span_) + static_cast<std::size_t>(t)] =
            game.deviation(members[static_cast<std::size_t>(j)], slot(t));
    }
    slot_suffix_.assign(static_cast<std::size_t>(span_) + 1, 0.0);
    prepare_bounds();
  }

  int span() const { return span_; }
  /// The game's slot of slot index t, and back.
  int slot(int t) const { return first_ + (backward_ ? span_ - 1 - t : t); }
  int local(int slot) const { return backward_ ? span_ - 1 - (slot - first_) : slot - first_; }
  Range window(int j) const {
    const int a = local(game_.first_slot(members_[static_cast<std::size_t>(j)]));
    const int b = local(game_.last_slot(members_[static_cast<std::size_t>(j)]));
    return {std::min(a, b), std::max(a, b)};
  }
  /// The best value reached with `waiting` still to leave after slot index t (by the last
  /// solve), or nullptr when that state was not kept.
  const double* reached(int t, std::uint64_t waiting) const {
    const Reached* r = layers_[static_cast<std::size_t>(t)].find(waiting);
    return r == nullptr ? nullptr : &r->value;
  }

  /// The fleet's utility when member j leaves at slot index slots[j].
  double value_of(const std::vector<int>& slots) {
    // Members by slot, file order within one (insertion sort: fleets are small and the
    // local search calls this often).
    std::vector<int>& order = order_;
    order.clear();
    for (std::size_t j = 0; j < slots.size(); ++j) {
      std::size_t at = order.size();
      order.push_back(static_cast<int>(j));
      while (at > 0 && slots[static_cast<std::size_t>(order[at - 1])] > slots[j]) {
        order[at] = order[at - 1];
        order[--at] = static_cast<int>(j);
      }
    }
    double total = 0;
    for (std::size_t begin = 0; begin < order.size();) {
      std::size_t end = begin;
      const int t = slots[static_cast<std::size_t>(order[begin])];
      while (end < order.size() && slots[static_cast<std::size_t>(order[end])] == t) total += join(order[end++], t);
      for (std::size_t q = begin; q < end; ++q) leave(order[q]);
      begin = end;
    }
    return total;
  }

  enum class Outcome { found, none, stopped };

  /// The best joint action with member j inside ranges[j], among those worth at least
  /// `floor` (the others are pruned): `found` with its slots and value, `none` when no
  /// joint action reaches the floor, `stopped` when the watch said stop.
  Outcome solve(const std::vector<Range>& ranges, double floor, std::vector<int>& slots, double& value,
                StopWatch& watch) {
    floor_ = floor;
    watch_ = &watch;
    starts_.assign(static_cast<std::size_t>(span_), 0);
    ends_.assign(static_cast<std::size_t>(span_), 0);
    for (int j = 0; j < k_; ++j) {
      starts_[static_cast<std::size_t>(ranges[static_cast<std::size_t>(j)].first)] |= bit(j);
      ends_[static_cast<std::size_t>(ranges[static_cast<std::size_t>(j)].last)] |= bit(j);
    }
    layers_.assign(static_cast<std::size_t>(span_), Layer{});
    Layer start;
    start.try_emplace(0, Reached{0.0, 0, 0});
    std::uint64_t later = all();
    for (int t = 0; t < span_; ++t) {
      later &= ~starts_[static_cast<std::size_t>(t)];
      const Layer& before = t == 0 ? start : layers_[static_cast<std::size_t>(t) - 1];
      t_ = t;
      later_bound_ = 0;
      later_price_ = 0;
      for (std::uint64_t m = later; m != 0; m &= m - 1) {
        later_bound_ += bound(std::countr_zero(m), t + 1);
        later_price_ += lambda_[static_cast<std::size_t>(std::countr_zero(m))];
      }
      layer_ = &layers_[static_cast<std::size_t>(t)];
      const bool ok = before.for_each([&](std::uint64_t waiting, const Reached& reached) {
        if ((++visits_ & 255) == 0 && watch.should_stop()) return false;
        double rest = later_bound_;
        double priced = later_price_ + slot_suffix_[static_cast<std::size_t>(t)];
        const std::uint64_t present = waiting | starts_[static_cast<std::size_t>(t)];
        for (std::uint64_t m = present; m != 0; m &= m - 1) {
          rest += bound(std::countr_zero(m), t);
          priced += lambda_[static_cast<std::size_t>(std::countr_zero(m))];
        }
        if (reached.value + std::min(rest, priced_ ? priced : 1e308) < floor_) return true;
        return expand(waiting, reached.value);
      });
      if (!ok) return Outcome::stopped;
    }
    const Reached* final = layers_.back().find(0);
    if (final == nullptr || final->value < floor_) return Outcome::none;
    value = final->value;
    slots.assign(static_cast<std::size_t>(k_), -1);
    std::uint64_t waiting = 0;
    for (int t = span_ - 1; t >= 0; --t) {
      const Reached& r = *layers_[static_cast<std::size_t>(t)].find(waiting);
      for (std::uint64_t c = r.chosen; c != 0; c &= c - 1) slots[static_cast<std::size_t>(std::countr_zero(c))] = t;
      waiting = r.previous;
    }
    return Outcome::found;
  }

 private:
  using Layer = StateTable<std::uint64_t, Reached>;
  static std::uint64_t bit(int j) { return std::uint64_t{1} << j; }
  std::uint64_t all() const { return k_ == 64 ? ~std::uint64_t{0} : bit(k_) - 1; }
  std::size_t cell(int t, int e) const {
    return static_cast<std::size_t>(t) * static_cast<std::size_t>(edges_) + static_cast<std::size_t>(e);
  }
  /// What a truck joining m fleet-mates and o others on an edge adds per metre.
  double added(int m, int o) const {
    return (m + 1) * game_.saving(m + 1 + o) - (m > 0 ? m * game_.saving(m + o) : 0.0);
  }
  double beta(int j, int t) const {
    return beta_[static_cast<std::size_t>(j) * static_cast<std::size_t>(span_) + static_cast<std::size_t>(t)];
  }

 public:
  /// Adds member j to the group forming at slot index t, returning what that adds.
  [[gnu::always_inline]] double join(int j, int t) {
    const auto& path = paths_[static_cast<std::size_t>(j)];
    const auto& lengths = lengths_[static_cast<std::size_t>(j)];
    double gain = -beta(j, t);
    for (std::size_t q = 0; q < path.size(); ++q) {
      int& m = counts_[static_cast<std::size_t>(path[q])];
      gain += added(m, others_[cell(t, path[q])]) * lengths[q];
      ++m;
    }
    return gain;
  }
  void leave(int j) {
    for (int e : paths_[static_cast<std::size_t>(j)]) --counts_[static_cast<std::size_t>(e)];
  }

 private:
  /// bound_[j][t]: the most member j can add at slot index t or later inside its window:
  /// per edge the most any joiner can add there (whatever number of fleet-mates it joins),
  /// less its deviation. Ranges only narrow windows, so the bound holds for them too.
  void prepare_bounds() {
    bound_.assign(static_cast<std::size_t>(k_) * (static_cast<std::size_t>(span_) + 1), -1e308);
    join_bound_.assign(static_cast<std::size_t>(k_) * (static_cast<std::size_t>(span_) + 1), -1e308);
    std::vector<double> best_add(static_cast<std::size_t>(span_) * static_cast<std::size_t>(edges_));
    for (int t = 0; t < span_; ++t) {
      for (int e = 0; e < edges_; ++e) {
        double most = -1e308;
        for (int m = 0; m < users_[static_cast<std::size_t>(e)]; ++m)
          most = std::max(most, added(m, others_[cell(t, e)]));
        best_add[cell(t, e)] = most;
      }
    }
    for (int j = 0; j < k_; ++j) {
      const Range w = window(j);
      double run = -1e308;
      for (int t = w.last; t >= w.first; --t) {
        double v = -beta(j, t);
        for (std::size_t q = 0; q < paths_[static_cast<std::size_t>(j)].size(); ++q)
          v += best_add[cell(t, paths_[static_cast<std::size_t>(j)][q])] * lengths_[static_cast<std::size_t>(j)][q];
        run = std::max(run, v);
        join_bound_[static_cast<std::size_t>(j) * (static_cast<std::size_t>(span_) + 1) + static_cast<std::size_t>(t)] =
            v;
        bound_[static_cast<std::size_t>(j) * (static_cast<std::size_t>(span_) + 1) + static_cast<std::size_t>(t)] = run;
      }
      for (int t = 0; t < w.first; ++t)
        bound_[static_cast<std::size_t>(j) * (static_cast<std::size_t>(span_) + 1) + static_cast<std::size_t>(t)] = run;
    }
  }
  double bound(int j, int t) const {
    return bound_[static_cast<std::size_t>(j) * (static_cast<std::size_t>(span_) + 1) + static_cast<std::size_t>(t)];
  }
  /// The most member j can add by joining the group at slot index t (-1e308 outside its window).
  double join_bound(int j, int t) const {
    return join_bound_[static_cast<std::size_t>(j) * (static_cast<std::size_t>(span_) + 1) +
                       static_cast<std::size_t>(t)];
  }

 public:
  /// About how many transitions the program has without bounds: 2^(trucks whose window
  /// holds the slot) per slot.
  double transitions_estimate() const {
    double total = 0;
    for (int t = 0; t < span_; ++t) {
      int open = 0;
      for (int j = 0; j < k_; ++j) open += window(j).first <= t && t <= window(j).last ? 1 : 0;
      total += std::ldexp(1.0, open);
    }
    return total;
  }

  /// The Lagrangian relaxation of "each truck leaves once": with a price lambda_j on each
  /// truck, M_t, the best group at slot t when each member pays its price, is a problem on
  /// the tree (only how many chosen trucks use each edge matters), solved exactly by a
  /// max-plus knapsack from the leaves up; sum_j lambda_j + sum_t M_t bounds every joint
  /// action. The prices take subgradient steps toward `incumbent` (Polyak's rule).
  void price(double incumbent, int iterations, StopWatch& watch) {
    lambda_.assign(static_cast<std::size_t>(k_), 0.0);
    for (int j = 0; j < k_; ++j) lambda_[static_cast<std::size_t>(j)] = std::max(0.0, bound(j, 0));
    std::vector<double> best_lambda = lambda_;
    std::vector<int> count(static_cast<std::size_t>(k_));
    double best = 1e308, theta = 1.0;
    int stall = 0;
    for (int it = 0; it < iterations && !watch.should_stop(); ++it) {
      std::fill(count.begin(), count.end(), 0);
      double dual = 0;
      for (double l : lambda_) dual += l;
      for (int t = 0; t < span_; ++t) dual += slot_best(t, &count);
      if (dual < best - 1e-12 * std::max(1.0, std::abs(best))) {
        best = dual;
        best_lambda = lambda_;
        stall = 0;
      } else if (++stall >= 8) {
        theta /= 2;
        stall = 0;
      }
      double norm = 0;
      for (int c : count) norm += static_cast<double>((1 - c) * (1 - c));
      if (norm == 0 || dual - incumbent <= 1e-9 || theta < 1e-6) break;
      const double step = theta * (dual - incumbent) / norm;
      for (int j = 0; j < k_; ++j)
        lambda_[static_cast<std::size_t>(j)] -= step * (1 - count[static_cast<std::size_t>(j)]);
    }
    lambda_ = best_lambda;
    slot_suffix_.assign(static_cast<std::size_t>(span_) + 1, 0.0);
    for (int t = span_ - 1; t >= 0; --t)
      slot_suffix_[static_cast<std::size_t>(t)] = slot_suffix_[static_cast<std::size_t>(t) + 1] + slot_best(t, nullptr);
    priced_ = true;
  }

 private:
  /// M_t at the current prices; adds 1 to count[j] for each member of the best group.
  double slot_best(int t, std::vector<int>* count) {
    std::vector<double> total{0.0};
    std::vector<std::vector<int>> root_split;
    for (int e : roots_) {
      std::vector<double> g = edge_best(e, t);
      root_split.emplace_back();
      total = convolve(total, g, root_split.back());
    }
    std::size_t m = static_cast<std::size_t>(std::max_element(total.begin(), total.end()) - total.begin());
    const double value = total[m];
    if (count != nullptr) {
      for (std::size_t r = roots_.size(); r-- > 0;) {
        const int b = root_split[r][m];
        trace_edge(roots_[r], t, b, *count);
        m -= static_cast<std::size_t>(b);
      }
    }
    return value;
  }

  /// max-plus convolution a (+) b, with split[m] the part of m taken from b.
  static std::vector<double> convolve(const std::vector<double>& a, const std::vector<double>& b,
                                      std::vector<int>& split) {
    std::vector<double> out(a.size() + b.size() - 1, -1e308);
    split.assign(out.size(), 0);
    for (std::size_t x = 0; x < a.size(); ++x) {
      for (std::size_t y = 0; y < b.size(); ++y) {
        if (a[x] + b[y] > out[x + y]) {
          out[x + y] = a[x] + b[y];
          split[x + y] = static_cast<int>(y);
        }
      }
    }
    return out;
  }

  /// The members of edge e's subtree allowed at t that end on e, cheapest first.
  std::vector<std::pair<double, int>> ending_costs(int e, int t) const {
    std::vector<std::pair<double, int>> costs;
    for (int j : ending_[static_cast<std::size_t>(e)]) {
      const Range w = window(j);
      if (w.first <= t && t <= w.last) costs.emplace_back(beta(j, t) + lambda_[static_cast<std::size_t>(j)], j);
    }
    std::sort(costs.begin(), costs.end());
    return costs;
  }

  /// g[m]: the best value of edge e's subtree at slot t with m chosen members using e.
  std::vector<double> edge_best(int e, int t) {
    const auto costs = ending_costs(e, t);
    std::vector<double> g{0.0};
    for (const auto& c : costs) g.push_back(g.back() - c.first);
    std::vector<int> split;
    for (int child : children_[static_cast<std::size_t>(e)]) g = convolve(g, edge_best(child, t), split);
    const int o = others_[cell(t, e)];
    const double d = edge_length_[static_cast<std::size_t>(e)];
    for (std::size_t m = 1; m < g.size(); ++m)
      g[m] += d * static_cast<double>(m) * game_.saving(static_cast<int>(m) + o);
    return g;
  }

  /// Counts the members of edge e's best subtree choice of m at slot t (recomputing the
  /// splits on the way down: the relaxation's trees are small).
  void trace_edge(int e, int t, int m, std::vector<int>& count) {
    const auto costs = ending_costs(e, t);
    std::vector<double> g{0.0};
    for (const auto& c : costs) g.push_back(g.back() - c.first);
    const auto& kids = children_[static_cast<std::size_t>(e)];
    std::vector<std::vector<int>> splits(kids.size());
    for (std::size_t c = 0; c < kids.size(); ++c) g = convolve(g, edge_best(kids[c], t), splits[c]);
    for (std::size_t c = kids.size(); c-- > 0;) {
      const int b = splits[c][static_cast<std::size_t>(m)];
      trace_edge(kids[c], t, b, count);
      m -= b;
    }
    for (int r = 0; r < m; ++r) ++count[static_cast<std::size_t>(costs[static_cast<std::size_t>(r)].second)];
  }

  /// Every choice of who leaves at slot t_ from the state `waiting` reached with `value`.
  bool expand(std::uint64_t waiting, double value) {
    const std::uint64_t available = waiting | starts_[static_cast<std::size_t>(t_)];
    const std::uint64_t must = available & ends_[static_cast<std::size_t>(t_)];
    free_.clear();
    double rest = later_bound_;
    double priced = priced_ ? later_price_ + slot_suffix_[static_cast<std::size_t>(t_) + 1] : 1e308;
    for (std::uint64_t r = available & ~must; r != 0; r &= r - 1) {
      const int j = std::countr_zero(r);
      free_.push_back(j);
      rest += bound(j, t_);
      priced += std::max(join_bound(j, t_), lambda_[static_cast<std::size_t>(j)]);
    }
    origin_ = waiting;
    base_ = value;
    double group = 0;
    for (std::uint64_t m = must; m != 0; m &= m - 1) group += join(std::countr_zero(m), t_);
    const bool ok = choose(0, must, available & ~must, group, rest, priced);
    for (std::uint64_t m = must; m != 0; m &= m - 1) leave(std::countr_zero(m));
    return ok;
  }

  /// Free member free_[next] and those after it wait or join; `rest` bounds what the free
  /// members from `next` on and the later ones can still add, and so does `priced` (by the
  /// relaxation: a member that waits is worth its price, the later slots their M_t).
  bool choose(std::size_t next, std::uint64_t chosen, std::uint64_t waiting, double group, double rest, double priced) {
    if (base_ + group + std::min(rest, priced) < floor_) return true;
    if (next == free_.size()) {
      if ((++visits_ & 255) == 0 && watch_->should_stop()) return false;
      // Growing briefly holds the old table and the new one: ask before a large growth (a
      // small one is covered by the watch's regular look at the memory).
      if (layer_->full() && layer_->bytes_after_growth() > kAskMemoryFrom &&
          watch_->would_exceed_memory(layer_->bytes_after_growth())) {
        watch_->should_stop();
        return false;
      }
      const double value = base_ + group;
      auto [reached, fresh] = layer_->try_emplace(waiting, Reached{value, origin_, chosen});
      // Ties keep the first transition found, so the result does not depend on the table.
      if (!fresh && value > reached->value) *reached = Reached{value, origin_, chosen};
      return true;
    }
    const int j = free_[next];
    const double now = bound(j, t_);
    const double price = lambda_[static_cast<std::size_t>(j)];
    const double priced_now = std::max(join_bound(j, t_), price);
    if (!choose(next + 1, chosen, waiting, group, rest - now + bound(j, t_ + 1), priced - priced_now + price))
      return false;
    const double gain = join(j, t_);
    const bool ok = choose(next + 1, chosen | bit(j), waiting & ~bit(j), group + gain, rest - now, priced - priced_now);
    leave(j);
    return ok;
  }

  const Game& game_;
  const std::vector<int>& members_;
  const int k_;
  const bool backward_;
  int first_ = 0;
  int span_ = 0;
  int edges_ = 0;
  std::vector<int> global_edge_;
  std::vector<int> users_;  // per local edge: fleet members on it
  std::vector<std::vector<int>> paths_;
  std::vector<std::vector<double>> lengths_;
  std::vector<int> others_;  // per slot index and local edge
  std::vector<int> counts_;  // the group being formed, per local edge
  std::vector<double> bound_;
  std::vector<double> join_bound_;
  std::vector<double> beta_;  // per member and slot index
  std::vector<int> order_;    // value_of's scratch
  std::vector<int> parent_;
  std::vector<std::vector<int>> ending_;
  std::vector<std::vector<int>> children_;
  std::vector<int> roots_;
  std::vector<double> edge_length_;
  bool priced_ = false;
  std::vector<double> lambda_ = std::vector<double>(64, 0.0);
  std::vector<double> slot_suffix_;
  double later_price_ = 0;
  std::vector<std::uint64_t> starts_, ends_;
  std::vector<Layer> layers_;
  std::vector<int> free_;
  Layer* layer_ = nullptr;
  StopWatch* watch_ = nullptr;
  double floor_ = 0, base_ = 0, later_bound_ = 0;
  std::uint64_t origin_ = 0, visits_ = 0;
  int t_ = 0;
};

/// Calls `visit(trial)` for every joint action that moves two trucks of `slots` together
/// to a slot of both windows, until it returns true; returns whether it did.
template <class Visit>
bool for_each_pair_move(const FleetProgram& program, const std::vector<int>& slots, Visit&& visit) {
  const int k = static_cast<int>(slots.size());
  std::vector<int> trial = slots;
  for (int i = 0; i < k; ++i) {
    for (int j = i + 1; j < k; ++j) {
      const Range a = program.window(i), b = program.window(j);
      for (int t = std::max(a.first, b.first); t <= std::min(a.last, b.last); ++t) {
        if (t == slots[static_cast<std::size_t>(i)] && t == slots[static_cast<std::size_t>(j)]) continue;
        trial[static_cast<std::size_t>(i)] = trial[static_cast<std::size_t>(j)] = t;
        if (visit(trial)) return true;
      }
      trial[static_cast<std::size_t>(i)] = slots[static_cast<std::size_t>(i)];
      trial[static_cast<std::size_t>(j)] = slots[static_cast<std::size_t>(j)];
    }
  }
  return false;
}

/// The same for every move of all the trucks of one slot together to another slot of all
/// their windows.
template <class Visit>
bool for_each_group_move(const FleetProgram& program, const std::vector<int>& slots, Visit&& visit) {
  const int k = static_cast<int>(slots.size());
  std::vector<int> trial = slots;
  for (int i = 0; i < k; ++i) {
    const int from = slots[static_cast<std::size_t>(i)];
    bool first = true;  // each group once, at its first truck
    for (int j = 0; j < i; ++j) first = first && slots[static_cast<std::size_t>(j)] != from;
    if (!first) continue;
    int lo = 0, hi = program.span() - 1;
    for (int j = 0; j < k; ++j) {
      if (slots[static_cast<std::size_t>(j)] != from) continue;
      lo = std::max(lo, program.window(j).first);
      hi = std::min(hi, program.window(j).last);
    }
    for (int to = lo; to <= hi; ++to) {
      if (to == from) continue;
      for (int j = 0; j < k; ++j) {
        if (slots[static_cast<std::size_t>(j)] == from) trial[static_cast<std::size_t>(j)] = to;
      }
      if (visit(trial)) return true;
    }
    for (int j = 0; j < k; ++j) trial[static_cast<std::size_t>(j)] = slots[static_cast<std::size_t>(j)];
  }
  return false;
}

/// Local search on the fleet's joint action: one truck to another slot, two trucks
/// together to a slot of both windows (one truck alone seldom gains by leaving to meet
/// another: the pair does), and all the trucks of one slot to another slot, until none
/// gains. Returns the value of `slots`, which it improves.
double improve(FleetProgram& program, std::vector<int>& slots, double value) {
  const int k = static_cast<int>(slots.size());
  bool moved = false;
  // Keeps a trial that gains; the moves are tried from the joint action at the start of
  // each kind, and any trial that beats the best so far is a valid improvement.
  const auto keep = [&](const std::vector<int>& trial) {
    const double v = program.value_of(trial);
    if (v > value + 1e-12 * std::max(1.0, std::abs(value))) {
      value = v;
      slots = trial;
      moved = true;
    }
    return false;
  };
  for (moved = true; moved;) {
    moved = false;
    std::vector<int> trial = slots;
    for (int j = 0; j < k; ++j) {
      const Range w = program.window(j);
      for (int t = w.first; t <= w.last; ++t) {
        trial = slots;
        trial[static_cast<std::size_t>(j)] = t;
        if (t != slots[static_cast<std::size_t>(j)]) keep(trial);
      }
    }
    const std::vector<int> start = slots;
    for_each_pair_move(program, start, keep);
    const std::vector<int> again = slots;
    for_each_group_move(program, again, keep);
  }
  return value;
}

/// The tie rule's choice among the joint actions worth at least `target`: slot by slot in
/// time order, the group that comes first when departures are listed in time order (one
/// slot's trucks in file order), i.e. the choices of each slot tried with the earliest
/// truck in file order joining first, kept as soon as the best completion, which the
/// backward program's layers hold, still reaches `target`.
class EarliestNearBest {
 public:
  EarliestNearBest(FleetProgram& forward, const FleetProgram& backward, int members, double target)
      : forward_(forward),
        backward_(backward),
        k_(members),
        target_(target),
        margin_(1e-12 * std::max(1.0, std::abs(target))) {}

  /// Member j's slot index (forward) in `slots`; false if no choice reached the target
  /// (rounding beyond the margin: the caller keeps the best joint action it knows).
  bool run(std::vector<int>& slots) {
    const int span = forward_.span();
    std::vector<std::uint64_t> starts(static_cast<std::size_t>(span), 0), ends(static_cast<std::size_t>(span), 0);
    for (int j = 0; j < k_; ++j) {
      starts[static_cast<std::size_t>(forward_.window(j).first)] |= std::uint64_t{1} << j;
      ends[static_cast<std::size_t>(forward_.window(j).last)] |= std::uint64_t{1} << j;
    }
    slots.assign(static_cast<std::size_t>(k_), -1);
    std::uint64_t waiting = 0, started = 0, ended = 0;
    for (int t = 0; t < span; ++t) {
      started |= starts[static_cast<std::size_t>(t)];
      ended |= ends[static_cast<std::size_t>(t)];
      t_ = t;
      span_ = span;
      open_ = started & ~ended;
      const std::uint64_t available = waiting | starts[static_cast<std::size_t>(t)];
      const std::uint64_t must = available & ends[static_cast<std::size_t>(t)];
      free_.clear();
      for (std::uint64_t r = available & ~must; r != 0; r &= r - 1) free_.push_back(std::countr_zero(r));
      double group = 0;
      for (std::uint64_t m = must; m != 0; m &= m - 1) group += forward_.join(std::countr_zero(m), t);
      chosen_ = 0;
      const bool found = pick(0, must, available & ~must, group);
      for (std::uint64_t m = must; m != 0; m &= m - 1) forward_.leave(std::countr_zero(m));
      if (!found) return false;
      for (std::uint64_t c = chosen_; c != 0; c &= c - 1) slots[static_cast<std::size_t>(std::countr_zero(c))] = t;
      prefix_ += value_;
      waiting = left_;
    }
    return true;
  }

 private:
  double completion(std::uint64_t waiting) const {
    if (t_ == span_ - 1) return waiting == 0 ? 0.0 : -1e308;
    const double* best = backward_.reached(span_ - 2 - t_, open_ & ~waiting);
    return best == nullptr ? -1e308 : *best;
  }

  bool pick(std::size_t next, std::uint64_t group_set, std::uint64_t waiting, double group) {
    if (next == free_.size()) {
      if (prefix_ + group + completion(waiting) < target_ - margin_) return false;
      chosen_ = group_set;
      value_ = group;
      left_ = waiting;
      return true;
    }
    const int j = free_[next];
    const std::uint64_t bit = std::uint64_t{1} << j;
    const double gain = forward_.join(j, t_);
    const bool joined = pick(next + 1, group_set | bit, waiting & ~bit, group + gain);
    forward_.leave(j);
    return joined || pick(next + 1, group_set, waiting, group);
  }

  FleetProgram& forward_;
  const FleetProgram& backward_;
  const int k_;
  const double target_, margin_;
  std::vector<int> free_;
  std::uint64_t open_ = 0, chosen_ = 0, left_ = 0;
  double prefix_ = 0, value_ = 0;
  int t_ = 0, span_ = 0;
};

}  // namespace

std::string fleet_size_message(const Players& players, int p) {
  return "fleet " + players.name(p) + " has " + std::to_string(players.members(p).size()) +
         " trucks; the exact fleet best response takes at most " + std::to_string(kMaxFleetTrucks);
}

FleetResponder::FleetResponder(const Game& game, Players players) : game_(game), players_(std::move(players)) {}

double FleetResponder::utility(const GameState& state, int p) const {
  double total = 0;
  for (int i : players_.members(p)) total += state.utility(i);
  return total;
}

std::optional<FleetResponse> FleetResponder::respond(const GameState& state, int p, StopWatch& watch) {
  const std::vector<int>& members = players_.members(p);
  FleetResponse out;
  if (members.size() == 1) {
    const BestResponse br = state.best_response(members.front(), Objective::utility);
    out.slots = {br.slot};
    out.value = br.value;
    out.current = br.current;
    out.moved = br.slot != state.slot_of(members.front());
    return out;
  }
  FleetProgram forward(game_, state, members, false);
  const int k = static_cast<int>(members.size());
  std::vector<int> current(members.size());
  for (std::size_t j = 0; j < members.size(); ++j) current[j] = forward.local(state.slot_of(members[j]));
  out.current = forward.value_of(current);
  // The incumbent prunes the program, and a good one prunes far more: the current joint
  // action improved by local search.
  std::vector<int> best = current;
  const double incumbent = improve(forward, best, out.current);
  // One program, run backward from the last slot, keeping every state on a joint action
  // within the tolerance of the incumbent (so of the best too, which is at least the
  // incumbent): its final value is the best, its layers the best completions.
  FleetProgram backward(game_, state, members, true);
  std::vector<Range> ranges(members.size());
  for (int j = 0; j < k; ++j) ranges[static_cast<std::size_t>(j)] = backward.window(j);
  // Where the program is small, the relaxation would cost more than it saves.
  if (backward.transitions_estimate() > pricing_from_) backward.price(incumbent, kPriceIterations, watch);
  std::vector<int> found;
  double value = 0;
  ++programs_;
  const double floor = incumbent - kTolerance - 1e-12 * std::max(1.0, std::abs(incumbent));
  const auto outcome = backward.solve(ranges, floor, found, value, watch);
  if (outcome == FleetProgram::Outcome::stopped) return std::nullopt;
  const double optimum = outcome == FleetProgram::Outcome::found ? std::max(value, incumbent) : incumbent;
  out.slots.resize(members.size());
  if (!(optimum > out.current + kTolerance)) {
    for (std::size_t j = 0; j < members.size(); ++j) out.slots[j] = state.slot_of(members[j]);
    out.value = out.current;
    return out;
  }
  std::vector<int> chosen;
  EarliestNearBest tie(forward, backward, k, optimum - kTolerance);
  if (!tie.run(chosen)) {
    // Only rounding beyond the margin can get here: the best joint action known stands.
    chosen = best;
    if (outcome == FleetProgram::Outcome::found && value > incumbent) {
      for (int j = 0; j < k; ++j)
        chosen[static_cast<std::size_t>(j)] = forward.local(backward.slot(found[static_cast<std::size_t>(j)]));
    }
  }
  for (std::size_t j = 0; j < members.size(); ++j) out.slots[j] = forward.slot(chosen[j]);
  out.value = forward.value_of(chosen);
  out.moved = true;
  return out;
}

std::optional<bool> FleetResponder::improvable(const GameState& state, int p, StopWatch& watch) {
  const std::vector<int>& members = players_.members(p);
  if (members.size() == 1) {
    const BestResponse br = state.best_response(members.front(), Objective::utility);
    return br.slot != state.slot_of(members.front());
  }
  FleetProgram program(game_, state, members, false);
  std::vector<int> slots(members.size());
  for (std::size_t j = 0; j < members.size(); ++j) slots[j] = program.local(state.slot_of(members[j]));
  const double current = program.value_of(slots);
  // Two trucks moving together, or all the trucks of one slot, are the commonest joint
  // gains: tried before the program.
  const auto gains = [&](const std::vector<int>& trial) { return program.value_of(trial) > current + kTolerance; };
  if (for_each_pair_move(program, slots, gains) || for_each_group_move(program, slots, gains)) return true;
  if (program.transitions_estimate() > pricing_from_) program.price(current + kTolerance, kPriceIterations, watch);
  std::vector<Range> ranges(members.size());
  for (std::size_t j = 0; j < members.size(); ++j) ranges[j] = program.window(static_cast<int>(j));
  double value = 0;
  ++programs_;
  const auto outcome = program.solve(ranges, current + kTolerance, slots, value, watch);
  if (outcome == FleetProgram::Outcome::stopped) return std::nullopt;
  return outcome == FleetProgram::Outcome::found && value > current + kTolerance;
}

}  // namespace platoon
