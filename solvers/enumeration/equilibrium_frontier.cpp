#include "solvers/enumeration/equilibrium_frontier.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <optional>

#include "solvers/exact/lagrangian.hpp"

namespace platoon {
namespace {

/// No slot passed up yet: every utility reaches it.
constexpr double kNothingPassed = -1e308;
/// No utility the member can still have passes the test.
constexpr double kNone = 1e308;
/// Subgradient steps for best_equilibrium's bound (as many as the maximisers take).
constexpr int kPriceIterations = 300;
/// best_equilibrium's first floor: this fraction of the bound under it; each pass that
/// finds no NE lowers it by this factor.
constexpr double kFirstGap = 1e-4;
constexpr double kGapGrowth = 1.5;

/// One state of a layer: who waits, the frontier's numbers (in the layer's value array),
/// how many partial profiles reach it and the best and worst welfare among them.
struct State {
  std::uint64_t waiting;
  std::size_t values;  // offset of its numbers in Layer::values
  ExactCount count;
  double best_welfare, best_potential;
  double worst_welfare, worst_potential;
  std::uint32_t best_from, worst_from;  // state of the layer before
  std::uint64_t best_group, worst_group;
};

/// The states after one slot. `carried` are the lanes whose members' windows go on past
/// the slot: each state holds one number per carried lane, in lane order.
class Layer {
 public:
  explicit Layer(std::uint64_t carried) : carried_(carried), width_(std::popcount(carried)) {}

  std::uint64_t carried() const { return carried_; }
  std::vector<State>& states() { return states_; }
  const std::vector<State>& states() const { return states_; }
  const double* values_of(const State& s) const { return values_.data() + s.values; }
  std::size_t bytes() const {
    return states_.capacity() * sizeof(State) + values_.capacity() * sizeof(double) + index_.capacity() * 4;
  }

  /// The state with these data, added when new (then `fresh`).
  State& find_or_add(std::uint64_t waiting, const double* numbers, bool& fresh) {
    if ((states_.size() + 1) * 2 > index_.size()) rehash();
    const std::size_t mask = index_.size() - 1;
    for (std::size_t at = hash(waiting, numbers) & mask;; at = (at + 1) & mask) {
      const std::uint32_t id = index_[at];
      if (id == kEmpty) {
        index_[at] = static_cast<std::uint32_t>(states_.size());
        State s{waiting, values_.size(), ExactCount(0), -1e308, 0, 1e308, 0, 0, 0, 0, 0};
        values_.insert(values_.end(), numbers, numbers + width_);
        states_.push_back(std::move(s));
        fresh = true;
        return states_.back();
      }
      State& s = states_[id];
      // No carried lane: no numbers (and memcmp must not see the empty array's null).
      if (s.waiting == waiting &&
          (width_ == 0 || std::memcmp(values_.data() + s.values, numbers, width_ * sizeof(double)) == 0)) {
        fresh = false;
        return s;
      }
    }
  }

 private:
  static constexpr std::uint32_t kEmpty = 0xffffffffU;
  std::size_t hash(std::uint64_t waiting, const double* numbers) const {
    std::uint64_t h = waiting * 0x9e3779b97f4a7c15ULL;
    for (int j = 0; j < width_; ++j) {
      std::uint64_t bits = 0;
      std::memcpy(&bits, numbers + j, sizeof bits);
      h = (h ^ bits) * 0xbf58476d1ce4e5b9ULL;
      h ^= h >> 29;
    }
    return static_cast<std::size_t>(h ^ (h >> 32));
  }
  void rehash() {
    index_.assign(std::max<std::size_t>(64, 2 * index_.size()), kEmpty);
    const std::size_t mask = index_.size() - 1;
    for (std::size_t id = 0; id < states_.size(); ++id) {
      std::size_t at = hash(states_[id].waiting, values_.data() + states_[id].values) & mask;
      while (index_[at] != kEmpty) at = (at + 1) & mask;
      index_[at] = static_cast<std::uint32_t>(id);
    }
  }

  std::uint64_t carried_;
  int width_;
  std::vector<State> states_;
  std::vector<double> values_;
  std::vector<std::uint32_t> index_;
};

class FrontierProgram {
 public:
  /// With `relaxation`, the program is branch and bound under a floor (set_floor,
  /// best_equilibrium).
  FrontierProgram(const Game& game, const Subgame& sub, StopWatch& watch,
                  SlotRelaxation<std::uint64_t>* relaxation = nullptr)
      : game_(game),
        sub_(sub),
        watch_(watch),
        f_(game.marginals(Objective::utility)),
        counts_(static_cast<std::size_t>(sub.edge_count), 0),
        numbers_(static_cast<std::size_t>(sub.width) + 1, 0.0),
        next_(static_cast<std::size_t>(sub.width) + 1, 0.0),
        relaxation_(relaxation) {
    std::size_t depth = 0;
    for (const auto& path : sub.paths) depth = std::max(depth, path.size());
    caps_.assign(depth, 0);
  }

  /// Branch and bound: the W a state must be able to reach from now on.
  void set_floor(double floor) { floor_ = floor; }

  /// May run again (another floor): the utility tables are kept.
  bool run(FrontierEquilibria& out) {
    // The utility tables grow with the frontier's width to the power of the paths' depth:
    // ask for their memory first, and build them under the watch.
    if (tables_.empty() && (watch_.would_exceed_memory(table_bytes()) || !tabulate_utilities())) return false;
    layers_.clear();
    layers_.reserve(static_cast<std::size_t>(sub_.slot_span()) + 1);
    layers_.emplace_back(0);
    bool fresh = false;
    State& start = layers_.back().find_or_add(0, numbers_.data(), fresh);
    start.count = ExactCount(1);
    start.best_welfare = start.worst_welfare = 0;
    for (int k = 0; k < sub_.slot_span(); ++k) {
      if (!expand(k)) return false;
      if (relaxation_ != nullptr) drop_dominated(layers_.back());
    }
    const std::vector<State>& last = layers_.back().states();
    if (last.empty()) return true;  // no NE (possible only outside potential games)
    const State& end = last.front();
    out.count = end.count;
    out.best = trace(end, true);
    out.worst = trace(end, false);
    return true;
  }

 private:
  /// Every utility member m could have at slot index t, with the counts on its path's
  /// edges that give it (non-increasing from the origin, at least 1 for m itself, at most
  /// the members in the window using the edge): the same sum as utility(), sorted.
  /// Thresholds are replaced by the least of these values that passes their test and
  /// that the members still free could make happen, so that states whose numbers differ
  /// but decide every later comparison alike are one state.
  struct UtilityTable {
    std::vector<double> values;
    std::vector<int> counts;  // values.size() x path length
  };
  /// How many count vectors member m's path can carry at slot index t (see above).
  double vectors(int m, int t) const {
    // ways[c]: sequences for the edges so far whose last count is c.
    const auto& path = sub_.paths[static_cast<std::size_t>(m)];
    std::vector<double> ways;
    for (std::size_t q = 0; q < path.size(); ++q) {
      const int cap = std::popcount(sub_.users_at(t, path[q]));
      std::vector<double> next(static_cast<std::size_t>(cap) + 1, 0.0);
      double below = 0;  // sum of ways[c'] for c' >= c, from the top
      for (int c = static_cast<int>(ways.size()) - 1; c > cap; --c) below += ways[static_cast<std::size_t>(c)];
      for (int c = cap; c >= 1; --c) {
        if (q == 0) {
          next[static_cast<std::size_t>(c)] = 1;
          continue;
        }
        if (c < static_cast<int>(ways.size())) below += ways[static_cast<std::size_t>(c)];
        next[static_cast<std::size_t>(c)] = below;
      }
      ways = std::move(next);
    }
    double total = 0;
    for (double w : ways) total += w;
    return path.empty() ? 1 : total;
  }
  std::size_t table_bytes() const {
    double bytes = 0;
    for (int m = 0; m < sub_.size(); ++m) {
      const double per =
          sizeof(double) + sizeof(int) * static_cast<double>(sub_.paths[static_cast<std::size_t>(m)].size());
      for (int t = sub_.window_start(m); t <= sub_.window_end(m); ++t) bytes += vectors(m, t) * per;
    }
    return bytes > 1e18 ? static_cast<std::size_t>(1e18) : static_cast<std::size_t>(bytes);
  }

  bool tabulate_utilities() {
    offsets_.assign(static_cast<std::size_t>(sub_.size()), 0);
    for (int m = 0; m < sub_.size(); ++m) {
      if (watch_.should_stop()) return false;
      offsets_[static_cast<std::size_t>(m)] = tables_.size() - static_cast<std::size_t>(sub_.window_start(m));
      const auto& path = sub_.paths[static_cast<std::size_t>(m)];
      const auto& lengths = sub_.lengths[static_cast<std::size_t>(m)];
      const std::size_t depth = path.size();
      for (int t = sub_.window_start(m); t <= sub_.window_end(m); ++t) {
        std::vector<int> cap(depth), c(depth, 1);
        for (std::size_t q = 0; q < depth; ++q) cap[q] = std::popcount(sub_.users_at(t, path[q]));
        std::vector<std::pair<double, std::size_t>> order;
        std::vector<int> all_counts;
        for (;;) {
          double v = -sub_.deviation(m, t);
          for (std::size_t q = 0; q < depth; ++q) v += f_[static_cast<std::size_t>(c[q] - 1)] * lengths[q];
          order.emplace_back(v, order.size());
          all_counts.insert(all_counts.end(), c.begin(), c.end());
          // The next count vector, the last edge fastest.
          std::size_t q = depth;
          while (q > 0 && (c[q - 1] >= cap[q - 1] || (q > 1 && c[q - 1] >= c[q - 2]))) --q;
          if (q == 0) break;
          ++c[q - 1];
          for (std::size_t r = q; r < depth; ++r) c[r] = 1;
        }
        std::sort(order.begin(), order.end());
        UtilityTable table;
        for (const auto& [v, at] : order) {
          table.values.push_back(v);
          table.counts.insert(table.counts.end(), all_counts.begin() + static_cast<std::ptrdiff_t>(at * depth),
                              all_counts.begin() + static_cast<std::ptrdiff_t>((at + 1) * depth));
        }
        tables_.push_back(std::move(table));
      }
    }
    return true;
  }

  /// The least utility member m can have at a slot after the current one that satisfies
  /// `test` (false below some value, true from it on) with counts the members still free
  /// there allow (`self`: m is among them); kNone when there is none.
  template <class Test>
  double least_possible(int m, bool self, Test test) {
    double least = kNone;
    const auto& path = sub_.paths[static_cast<std::size_t>(m)];
    const std::size_t depth = path.size();
    for (int t = slot_ + 1; t <= sub_.window_end(m); ++t) {
      const UtilityTable& table = tables_[offsets_[static_cast<std::size_t>(m)] + static_cast<std::size_t>(t)];
      const std::uint64_t free = possible_[static_cast<std::size_t>(t - slot_ - 1)];
      for (std::size_t q = 0; q < depth; ++q)
        caps_[q] = std::popcount(sub_.users_at(t, path[q]) & free) + (self ? 0 : 1);
      const auto first =
          std::partition_point(table.values.begin(), table.values.end(), [&](double v) { return !test(v); });
      for (auto it = first; it != table.values.end() && *it < least; ++it) {
        const int* c = table.counts.data() + static_cast<std::size_t>(it - table.values.begin()) * depth;
        bool fits = true;
        for (std::size_t q = 0; q < depth && fits; ++q) fits = c[q] <= caps_[q];
        if (fits) {
          least = *it;
          break;
        }
      }
    }
    return least;
  }

  /// possible_[t - slot - 1]: the lanes at slot index t whose members may still leave
  /// there, once the state after the current slot has `waiting` and carries `carried`.
  void prepare_possible(std::uint64_t waiting, std::uint64_t carried) {
    const std::uint64_t decided = carried & ~waiting;
    int horizon = slot_;
    for (std::uint64_t c = carried; c != 0; c &= c - 1)
      horizon = std::max(horizon, sub_.window_end(static_cast<int>(member(std::countr_zero(c)))));
    possible_.resize(static_cast<std::size_t>(horizon - slot_));
    for (int t = slot_ + 1; t <= horizon; ++t) {
      std::uint64_t mask = sub_.in_window[static_cast<std::size_t>(t)];
      for (std::uint64_t d = decided; d != 0; d &= d - 1) {
        const int lane = std::countr_zero(d);
        if (sub_.window_end(static_cast<int>(member(lane))) >= t) mask &= ~(std::uint64_t{1} << lane);
      }
      possible_[static_cast<std::size_t>(t - slot_ - 1)] = mask;
    }
  }

  /// Fills the layer of slot k from the one before.
  bool expand(int k) {
    const std::size_t t = static_cast<std::size_t>(k);
    const std::uint64_t carried = sub_.in_window[t] & ~sub_.ends[t];
    layers_.emplace_back(carried);  // reserved: the layer before stays where it is
    Layer& after = layers_.back();
    Layer& prior = layers_[layers_.size() - 2];
    slot_ = k;
    for (std::size_t id = 0; id < prior.states().size(); ++id) {
      if ((id & 63) == 0 && (watch_.should_stop() || watch_.would_exceed_memory(after.bytes()))) return false;
      const State& s = prior.states()[id];
      if (s.best_welfare == kDominated) continue;
      from_ = static_cast<std::uint32_t>(id);
      // The numbers of the members carried into this slot, by lane.
      const double* numbers = prior.values_of(s);
      std::fill(by_lane_.begin(), by_lane_.end(), kNothingPassed);
      int j = 0;
      for (std::uint64_t c = prior.carried(); c != 0; c &= c - 1) by_lane_[std::countr_zero(c)] = numbers[j++];
      decided_ = prior.carried() & ~s.waiting;
      const std::uint64_t available = s.waiting | sub_.starts[t];
      const std::uint64_t must = available & sub_.ends[t];
      free_.clear();
      for (std::uint64_t r = available & ~must; r != 0; r &= r - 1) free_.push_back(std::countr_zero(r));
      bool alive = true;
      for (std::uint64_t m = must; m != 0; m &= m - 1) alive = join(std::countr_zero(m)) && alive;
      const bool ok = !alive || choose(0, must, available & ~must, prior, after);
      for (std::uint64_t m = must; m != 0; m &= m - 1) leave(std::countr_zero(m));
      if (!ok) return false;
    }
    return true;
  }

  /// Adds the member on `lane` to the slot's group; false when, with a non-decreasing
  /// table, a member decided before would already gain by coming here (more joiners only
  /// make that worse).
  bool join(int lane) {
    for (int e : sub_.paths[member(lane)]) ++counts_[static_cast<std::size_t>(e)];
    if (!game_.saving_nondecreasing()) return true;
    for (std::uint64_t d = decided_; d != 0; d &= d - 1) {
      const int other = std::countr_zero(d);
      if (utility(member(other), false) >= by_lane_[other]) return false;
    }
    return true;
  }
  void leave(int lane) {
    for (int e : sub_.paths[member(lane)]) --counts_[static_cast<std::size_t>(e)];
  }
  std::size_t member(int lane) const { return static_cast<std::size_t>(sub_.member_at(slot_, lane)); }

  /// u of member m at the current slot with the group's counts (`inside`: m is counted).
  /// The same sum in the same order as the listing search, so near-ties decide alike.
  double utility(std::size_t m, bool inside) const {
    const auto& path = sub_.paths[m];
    const auto& lengths = sub_.lengths[m];
    const int self = inside ? 1 : 0;
    double v = -sub_.deviation(static_cast<int>(m), slot_);
    for (std::size_t j = 0; j < path.size(); ++j)
      v += f_[static_cast<std::size_t>(counts_[static_cast<std::size_t>(path[j])] - self)] * lengths[j];
    return v;
  }

  /// With a non-decreasing table, a member that shares no edge at a slot other than its
  /// preferred one would gain at least its deviation cost there by going to its preferred
  /// slot (it saves at least f(1) per metre anywhere): no NE has it here. The margin keeps
  /// the rule to gains the check itself would see.
  bool alone_elsewhere(std::size_t m, double u) const {
    if (!game_.saving_nondecreasing()) return false;
    const auto& path = sub_.paths[m];
    if (path.empty() || counts_[static_cast<std::size_t>(path.front())] > 1) return false;
    const int vehicle = sub_.vehicles[m];
    const int here = sub_.first_slot + slot_;
    if (here == game_.preferred_slot(vehicle)) return false;
    return sub_.deviation(static_cast<int>(m), slot_) > kTolerance + 1e-12 * std::max(1.0, std::abs(u));
  }

  /// W (and Phi) of the slot's group as chosen so far.
  double slot_welfare(std::uint64_t group, double* potential) const {
    double welfare = 0, phi = 0;
    for (int e = 0; e < sub_.edge_count; ++e) {
      const int n = counts_[static_cast<std::size_t>(e)];
      if (n == 0) continue;
      welfare += game_.welfare_term(n) * sub_.edge_lengths[static_cast<std::size_t>(e)];
      phi += game_.potential_term(n) * sub_.edge_lengths[static_cast<std::size_t>(e)];
    }
    for (std::uint64_t g = group; g != 0; g &= g - 1) {
      const double beta = sub_.deviation(static_cast<int>(member(std::countr_zero(g))), slot_);
      welfare -= beta;
      phi -= beta;
    }
    if (potential != nullptr) *potential = phi;
    return welfare;
  }

  /// Branch and bound in the tree of choices: whether no choice of the free members from
  /// `next` on can bring the state's W over the floor. Each of them either joins (the slot
  /// gains its edge terms, less its deviation; the bound on the rest loses its price) or
  /// waits, so the most is the relaxation's forced_increment over them.
  bool below_floor(std::size_t next, std::uint64_t group, std::uint64_t waiting, const Layer& prior) {
    std::uint64_t optional = 0;
    for (std::size_t j = next; j < free_.size(); ++j) optional |= std::uint64_t{1} << free_[j];
    const double most = prior.states()[from_].best_welfare + slot_welfare(group, nullptr) + tail_bound(waiting) +
                        relaxation_->forced_increment(slot_, optional, counts_);
    return most < floor_;
  }

  bool choose(std::size_t next, std::uint64_t group, std::uint64_t waiting, const Layer& prior, Layer& after) {
    if (next == free_.size()) return settle(group, waiting, prior, after);
    if (relaxation_ && free_.size() - next >= kBoundDepth && below_floor(next, group, waiting, prior)) return true;
    const int lane = free_[next];
    const std::uint64_t bit = std::uint64_t{1} << lane;
    // High in the tree of choices, a member left waiting that no later slot can satisfy
    // any more ends the branch: with a non-decreasing table more joiners only raise what
    // it passes up here and take away partners later (kPruneDepth: below it the checks
    // would cost more than the few settles they save: 6 measured best of 1-12 on the hub
    // day, 1.3-1.5 times faster than none).
    const bool prune = game_.saving_nondecreasing() && free_.size() - next > kPruneDepth;
    if (!(prune && unsatisfiable(lane, waiting, after)) && !choose(next + 1, group, waiting, prior, after))
      return false;
    bool alive = join(lane);
    if (alive && prune) {
      for (std::size_t j = 0; j < next && alive; ++j) {
        const int other = free_[j];
        if (((group >> other) & 1) == 0) alive = !unsatisfiable(other, waiting & ~bit, after);
      }
    }
    const bool ok = !alive || choose(next + 1, group | bit, waiting & ~bit, prior, after);
    leave(lane);
    return ok;
  }

  static constexpr std::size_t kPruneDepth = 6;
  static constexpr std::size_t kBoundDepth = 2;

  /// Whether the member on `lane`, waiting past this slot with the group chosen so far,
  /// can no longer leave at a utility within the tolerance of the best it passed up (as
  /// settle's test, with every lane in `waiting` still free later: a relaxation).
  bool unsatisfiable(int lane, std::uint64_t waiting, const Layer& after) {
    prepare_possible(waiting, after.carried());
    const std::size_t m = member(lane);
    const double here = utility(m, false);
    const double number = by_lane_[lane];
    return least_possible(static_cast<int>(m), true,
                          [&](double v) { return v >= number && !(here > v + kTolerance); }) == kNone;
  }

  /// The slot's group is chosen: check every comparison with this slot, then add the
  /// state it leads to. False only when a limit stops the program.
  bool settle(std::uint64_t group, std::uint64_t waiting, const Layer& prior, Layer& after) {
    if (watch_.count_node()) return false;
    const std::size_t t = static_cast<std::size_t>(slot_);
    // Branch and bound: the cheapest test first. The count needs W only for the states
    // that pass the comparisons, below.
    double potential = 0;
    double welfare = 0;
    if (relaxation_ != nullptr) {
      welfare = slot_welfare(group, &potential);
      if (prior.states()[from_].best_welfare + welfare + tail_bound(waiting) < floor_) return true;
    }
    // First every comparison with this slot, then (for the states that survive) the
    // numbers the later comparisons need.
    for (std::uint64_t p = sub_.in_window[t]; p != 0; p &= p - 1) {
      const int lane = std::countr_zero(p);
      const std::size_t m = member(lane);
      // by_lane_ holds the canonical numbers: a waiting member accepts utilities from its
      // number on, a decided one would move for its number or more.
      if ((group >> lane) & 1) {
        const double u = utility(m, true);
        if (u < by_lane_[lane]) return true;  // a slot passed up beats this one
        if (alone_elsewhere(m, u)) return true;
      } else if ((decided_ >> lane) & 1) {
        if (utility(m, false) >= by_lane_[lane]) return true;  // it would come here
      }
    }
    prepare_possible(waiting, after.carried());
    for (std::uint64_t p = after.carried(); p != 0; p &= p - 1) {
      const int lane = std::countr_zero(p);
      const std::size_t m = member(lane);
      const int mm = static_cast<int>(m);
      const double number = by_lane_[lane];
      double& out = next_[static_cast<std::size_t>(lane)];
      if ((group >> lane) & 1) {
        const double stay = utility(m, true);
        out = least_possible(mm, false, [&](double v) { return v > stay + kTolerance; });
      } else if ((decided_ >> lane) & 1) {
        out = least_possible(mm, false, [&](double v) { return v >= number; });
      } else {
        // It must still leave later at a utility within the tolerance of the best passed
        // up, this slot included.
        const double here = utility(m, false);
        out = least_possible(mm, true, [&](double v) { return v >= number && !(here > v + kTolerance); });
        if (out == kNone) return true;
      }
    }
    int j = 0;
    for (std::uint64_t c = after.carried(); c != 0; c &= c - 1)
      numbers_[static_cast<std::size_t>(j++)] = next_[static_cast<std::size_t>(std::countr_zero(c))];
    if (relaxation_ == nullptr) welfare = slot_welfare(group, &potential);
    const State& from = prior.states()[from_];
    bool fresh = false;
    State& to = after.find_or_add(waiting, numbers_.data(), fresh);
    to.count.add(from.count);
    if (from.best_welfare + welfare > to.best_welfare) {
      to.best_welfare = from.best_welfare + welfare;
      to.best_potential = from.best_potential + potential;
      to.best_from = from_;
      to.best_group = group;
    }
    if (from.worst_welfare + welfare < to.worst_welfare) {
      to.worst_welfare = from.worst_welfare + welfare;
      to.worst_potential = from.worst_potential + potential;
      to.worst_from = from_;
      to.worst_group = group;
    }
    return true;
  }

  /// Branch and bound looks for the best NE only: a state is dropped when another with the
  /// same waiting members has W so far at least its own and asks no more of the rest (each
  /// decided member's number at least its, each waiting one's at most): every way on from
  /// it is a way on from the other, as good. Each state is held against the first
  /// kDominanceChecks kept before it (best W first), which catches most: on the hub day's
  /// 493-truck chain the last pass took 4.0 s against 5.9 s.
  void drop_dominated(Layer& layer) {
    std::vector<State>& states = layer.states();
    std::vector<std::uint32_t> order(states.size());
    for (std::size_t id = 0; id < order.size(); ++id) order[id] = static_cast<std::uint32_t>(id);
    std::sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) {
      const State& x = states[a];
      const State& y = states[b];
      return x.waiting != y.waiting ? x.waiting < y.waiting : x.best_welfare > y.best_welfare;
    });
    const auto asks_no_more = [&](const State& a, const State& b) {
      const double* x = layer.values_of(a);
      const double* y = layer.values_of(b);
      int j = 0;
      for (std::uint64_t c = layer.carried(); c != 0; c &= c - 1, ++j) {
        const bool waits = ((a.waiting >> std::countr_zero(c)) & 1) != 0;
        if (waits ? x[j] > y[j] : x[j] < y[j]) return false;
      }
      return true;
    };
    std::vector<std::uint32_t> kept;
    for (std::size_t at = 0; at < order.size(); ++at) {
      State& s = states[order[at]];
      if (at == 0 || states[order[at - 1]].waiting != s.waiting) kept.clear();
      const std::size_t checks = std::min(kept.size(), kDominanceChecks);
      bool dominated = false;
      for (std::size_t k = 0; k < checks && !dominated; ++k) dominated = asks_no_more(states[kept[k]], s);
      if (dominated) {
        s.best_welfare = kDominated;
      } else {
        kept.push_back(order[at]);
      }
    }
  }
  static constexpr std::size_t kDominanceChecks = 64;
  static constexpr double kDominated = -1e308;

  /// What the members waiting after the current slot and those whose windows open later
  /// can add to W from the next slot on, at most (lagrangian.hpp).
  double tail_bound(std::uint64_t waiting) const {
    const int next = slot_ + 1;
    if (next >= sub_.slot_span()) return 0;
    return relaxation_->bound(next, waiting | sub_.starts[static_cast<std::size_t>(next)]);
  }

  LocalEquilibrium trace(const State& end, bool best) const {
    LocalEquilibrium e;
    e.slots.assign(static_cast<std::size_t>(sub_.size()), -1);
    e.welfare = best ? end.best_welfare : end.worst_welfare;
    e.potential = best ? end.best_potential : end.worst_potential;
    const State* at = &end;
    for (std::size_t layer = layers_.size() - 1; layer > 0; --layer) {
      const int k = static_cast<int>(layer) - 1;
      for (std::uint64_t g = best ? at->best_group : at->worst_group; g != 0; g &= g - 1)
        e.slots[static_cast<std::size_t>(sub_.member_at(k, std::countr_zero(g)))] = sub_.first_slot + k;
      at = &layers_[layer - 1].states()[best ? at->best_from : at->worst_from];
    }
    return e;
  }

  const Game& game_;
  const Subgame& sub_;
  StopWatch& watch_;
  const std::vector<double>& f_;         // f(m + 1) at index m
  std::vector<int> counts_;              // the slot's group, per local edge
  std::vector<UtilityTable> tables_;     // per member and slot of its window, see tabulate_utilities
  std::vector<std::uint64_t> possible_;  // see prepare_possible
  std::vector<int> caps_;                // per edge of a path, see least_possible
  std::vector<std::size_t> offsets_;     // where member m's row would hold slot index 0
  std::vector<Layer> layers_;
  std::vector<double> numbers_;  // the new state's numbers, carried lanes in order
  std::vector<double> next_;     // the same by lane
  std::vector<double> by_lane_ = std::vector<double>(64, kNothingPassed);
  std::vector<int> free_;
  std::uint64_t decided_ = 0;  // lanes of members that left before this slot
  std::uint32_t from_ = 0;
  int slot_ = 0;
  SlotRelaxation<std::uint64_t>* relaxation_;  // branch and bound: the bound on what is left
  double floor_ = -1e308;                      // and the W a state must be able to reach
};

}  // namespace

bool count_equilibria(const Game& game, const Subgame& sub, StopWatch& watch, FrontierEquilibria& out) {
  FrontierProgram program(game, sub, watch);
  return program.run(out);
}

bool best_equilibrium(const Game& game, const Subgame& sub, double known, StopWatch& watch,
                      std::optional<LocalEquilibrium>& out) {
  std::vector<double> platoon_term(static_cast<std::size_t>(sub.size()) + 1, 0.0);
  for (int n = 1; n <= sub.size(); ++n) platoon_term[static_cast<std::size_t>(n)] = game.welfare_term(n);
  SlotRelaxation<std::uint64_t> relaxation(sub, platoon_term, watch);
  // No profile is repaired from the relaxed solutions: the known NE is the target.
  relaxation.optimise(known, kPriceIterations, [](const std::vector<int>&) { return -1e308; });
  const double bound = relaxation.total_bound();
  // The known NE's floor is held a little low, so that rounding in another order of
  // summation never cuts the path of an NE as good as it.
  const double lowest = known - 1e-9 * std::max(1.0, std::abs(known));
  // Floors from just under the bound down to the known NE's: a pass that finds an NE has
  // found the best (every NE above its floor was kept), and one with a high floor is
  // quick, so the slack the last pass carries is at most kGapGrowth times what was needed
  // (the hub day's chain of 493 trucks: the known NE 16.6 under the bound, its best 7.7).
  FrontierProgram program(game, sub, watch, &relaxation);
  for (double gap = kFirstGap * std::max(1.0, std::abs(bound));; gap *= kGapGrowth) {
    const double floor = std::max(lowest, bound - gap);
    program.set_floor(floor);
    FrontierEquilibria found;
    if (!program.run(found)) return false;
    if (!found.count.is_zero()) {
      out = found.best;
      return true;
    }
    if (floor == lowest) break;
  }
  out.reset();
  return true;
}

}  // namespace platoon
