// The listing search of one sub-game (listing_search.hpp).
#include "solvers/enumeration/listing_search.hpp"

#include <algorithm>
#include <bit>
#include <climits>
#include <cmath>
#include <cstdint>
#include <vector>

#include "model/game.hpp"

namespace platoon {
namespace {

class SubgameSearch {
 public:
  /// With `count_past_list` the search lists max_listed NE and counts the rest; otherwise
  /// it gives up at the first NE past the list (`overflowed`).
  SubgameSearch(const Game& game, const Subgame& sub, StopWatch& watch, std::size_t max_listed,
                bool count_past_list = false)
      : game_(game),
        sub_(sub),
        watch_(watch),
        max_listed_(max_listed),
        count_past_list_(count_past_list),
        f_(game.marginals(Objective::utility)),
        counts_(static_cast<std::size_t>(sub.slot_span()) * static_cast<std::size_t>(sub.edge_count), 0),
        reach_(counts_.size(), 0),
        pending_(static_cast<std::size_t>(sub.slot_span())),
        slot_(static_cast<std::size_t>(sub.size()), -1),
        stay_(static_cast<std::size_t>(sub.size()), 0.0),
        cap_stay_(static_cast<std::size_t>(sub.size()), 0.0) {}

  /// Fills `out`; false when a limit stopped the search (the watch says which) or when
  /// more than max-listed NE were found (then `overflowed`, and `out` lists the first
  /// max-listed of them).
  bool run(LocalSet& out) {
    out_ = &out;
    undecided_ = sub_.all;
    best_before_.assign(static_cast<std::size_t>(sub_.slot_span()) + 1,
                        std::vector<double>(static_cast<std::size_t>(sub_.size()), -1e308));
    prepare_pairs();
    // cheapest_after_[m][k]: the slot index after k in m's window where its deviation is
    // least (-1: none).
    const std::size_t span = static_cast<std::size_t>(sub_.slot_span());
    cheapest_after_.assign(static_cast<std::size_t>(sub_.size()) * span, -1);
    for (int m = 0; m < sub_.size(); ++m) {
      int best = -1;
      for (int k = sub_.slot_span() - 1; k >= 0; --k) {
        cheapest_after_[static_cast<std::size_t>(m) * span + static_cast<std::size_t>(k)] = best;
        if (k >= window_start(m) && k <= window_end(m) &&
            (best < 0 || sub_.deviation(m, k) <= sub_.deviation(m, best))) {
          best = k;
        }
      }
    }
    // A search that runs to its end (counting past a full list) decides the members with
    // the longest paths first at each slot: they share the most, so their choices cut the
    // most (a crowd of 20 at alpha 100: 2.9 times faster); the list it keeps is still the
    // file order's first (record). One that may give up at a full list, for the frontier to
    // count the rest, lists what it met first, so it takes them in file order.
    branch_order_.resize(static_cast<std::size_t>(sub_.size()));
    for (int m = 0; m < sub_.size(); ++m) branch_order_[static_cast<std::size_t>(m)] = m;
    if (count_past_list_) {
      std::stable_sort(branch_order_.begin(), branch_order_.end(), [&](int a, int b) {
        return sub_.paths[static_cast<std::size_t>(a)].size() > sub_.paths[static_cast<std::size_t>(b)].size();
      });
    }
    const bool ok = at_slot(0, 0);
    // The NE in the order of a search of the members in file order (stable listings and
    // ties between equal W, whatever order the search takes them in).
    if (listed_is_heap_) {
      std::sort_heap(out.listed.begin(), out.listed.end(), canonical_less);
    } else {
      std::sort(out.listed.begin(), out.listed.end(), canonical_less);
    }
    return ok;
  }

  /// Whether `a` comes before `b` in a search that takes the members in file order, waiting
  /// before leaving: at the first slot where they differ, the first member there in one
  /// and not the other is waiting in the earlier.
  static bool canonical_less(const LocalEquilibrium& a, const LocalEquilibrium& b) {
    int first = INT_MAX;
    for (std::size_t m = 0; m < a.slots.size(); ++m) {
      if (a.slots[m] != b.slots[m]) first = std::min({first, a.slots[m], b.slots[m]});
    }
    if (first == INT_MAX) return false;  // the same profile
    for (std::size_t m = 0; m < a.slots.size(); ++m) {
      const bool in_a = a.slots[m] == first, in_b = b.slots[m] == first;
      if (in_a != in_b) return !in_a;
    }
    return false;
  }
  bool overflowed() const { return overflowed_; }

 private:
  int* counts_at(int k) {
    return counts_.data() + static_cast<std::size_t>(k) * static_cast<std::size_t>(sub_.edge_count);
  }

  /// u of member m if it were at slot index k, given the counts there (`inside`: m is counted).
  double value(int m, int k, bool inside) {
    const int* c = counts_at(k);
    const auto& path = sub_.paths[static_cast<std::size_t>(m)];
    const auto& lengths = sub_.lengths[static_cast<std::size_t>(m)];
    const int self = inside ? 1 : 0;
    double v = -sub_.deviation(m, k);
    for (std::size_t j = 0; j < path.size(); ++j) v += f_[static_cast<std::size_t>(c[path[j]] - self)] * lengths[j];
    return v;
  }
  int window_start(int m) const { return sub_.window_start(m); }
  int window_end(int m) const { return sub_.window_end(m); }

  void place(int m, int k, int delta) {
    int* c = counts_at(k);
    for (int e : sub_.paths[static_cast<std::size_t>(m)]) c[e] += delta;
  }

  /// With the group at slot index k final, the comparisons with slot k are exact: members
  /// there stay at v(k) and must not gain by going back to a decided slot; members decided
  /// before must not gain by coming to k; everyone else remembers the best of the decided
  /// slots (`best_before`) in `next`. False when some vehicle would certainly move.
  bool consistent(int k, std::uint64_t group, std::vector<double>& next) {
    const std::vector<double>& before = best_before_[static_cast<std::size_t>(k)];
    next = before;
    for (std::uint64_t present = sub_.in_window[static_cast<std::size_t>(k)]; present != 0; present &= present - 1) {
      const int m = std::countr_zero(present);
      const bool inside = (group >> m) & 1;
      const double v = value(m, k, inside);
      const int s = slot_[static_cast<std::size_t>(m)];
      if (inside) {
        stay_[static_cast<std::size_t>(m)] = v;
        cap_stay_[static_cast<std::size_t>(m)] = v;
        if (before[static_cast<std::size_t>(m)] > v + kTolerance) return false;
        if (floor_after(m, k) > v + kTolerance) return false;
      } else if (s >= 0) {
        if (v > stay_[static_cast<std::size_t>(m)] + kTolerance) return false;
      } else {
        next[static_cast<std::size_t>(m)] = std::max(before[static_cast<std::size_t>(m)], v);
      }
    }
    return true;
  }

  /// A member that waits past slot k will leave later, at a utility no better than what the
  /// largest platoon still possible on each of its edges could give. If some decided slot
  /// in its window already beats that, it will certainly want to move: no NE below.
  bool waiting_can_stay(int k, std::uint64_t waiting, std::uint64_t undecided, const std::vector<double>& best_now) {
    for (std::uint64_t w = waiting; w != 0; w &= w - 1) {
      const int m = std::countr_zero(w);
      if (!may_reach(m, k, undecided, sub_.all & ~undecided, best_now[static_cast<std::size_t>(m)])) return false;
    }
    return true;
  }

  /// Whether waiting member r could still leave after slot index k at a utility of at least
  /// `wanted` (its best decided slot) less the tolerance. Slot by slot, each edge of its path
  /// carries at most the undecided members whose window holds the slot. With a
  /// non-decreasing saving table the decided members cap more: a decided m that could take
  /// the slot would gain f(n+1) >= f(n) on each edge it shares with r, so r's savings on
  /// that shared prefix are at most what m's staying allows.
  /// `undecided` (a superset of) the members that may still leave after k, `decided` those
  /// whose stay_ is final.
  bool may_reach(int r, int k, std::uint64_t undecided, std::uint64_t decided, double wanted) {
    return may_reach(r, k, undecided, decided, wanted, stay_);
  }
  /// The same with `stays` (at least each decided member's utility) as their caps.
  bool may_reach(int r, int k, std::uint64_t undecided, std::uint64_t decided, double wanted,
                 const std::vector<double>& stays) {
    const auto& path = sub_.paths[static_cast<std::size_t>(r)];
    const auto& lengths = sub_.lengths[static_cast<std::size_t>(r)];
    suffix_.resize(path.size() + 1);
    // Only the members that share an edge with r cap its savings there.
    const std::uint64_t cappers = decided & sharers_[static_cast<std::size_t>(r)];
    std::uint64_t last_rivals = ~std::uint64_t{0};
    const auto reaches = [&](int t) {
      const std::uint64_t rivals = undecided & ~(std::uint64_t{1} << r) & sub_.in_window[static_cast<std::size_t>(t)];
      if (rivals != last_rivals) {  // in a crowd every window holds t: the same suffix
        last_rivals = rivals;
        suffix_[path.size()] = 0;
        for (std::size_t j = path.size(); j-- > 0;) {
          suffix_[j] =
              suffix_[j + 1] +
              game_.best_share(1 + std::popcount(sub_.users[static_cast<std::size_t>(path[j])] & rivals)) * lengths[j];
        }
      }
      const double needed = wanted - kTolerance + sub_.deviation(r, t);
      double cap = suffix_[0];
      if (nondecreasing_) {
        for (std::uint64_t d = cappers & sub_.in_window[static_cast<std::size_t>(t)]; d != 0 && cap >= needed;
             d &= d - 1) {
          const int m = std::countr_zero(d);
          const std::size_t pair =
              static_cast<std::size_t>(m) * static_cast<std::size_t>(sub_.size()) + static_cast<std::size_t>(r);
          const double allowed =
              stays[static_cast<std::size_t>(m)] + kTolerance + sub_.deviation(m, t) - off_path_[pair];
          cap = std::min(cap, allowed + suffix_[static_cast<std::size_t>(shared_[pair])]);
        }
      }
      return cap >= needed;
    };
    // The slot after k where r pays least first: where a reachable one usually is.
    const int cheapest = cheapest_after_[static_cast<std::size_t>(r) * static_cast<std::size_t>(sub_.slot_span()) +
                                         static_cast<std::size_t>(k)];
    if (cheapest < 0) return false;
    if (reaches(cheapest)) return true;
    for (int t = k + 1; t <= window_end(r); ++t) {
      if (t != cheapest && reaches(t)) return true;
    }
    return false;
  }

  /// Per ordered pair (m, r): how many leading edges P(m) and P(r) share, and the least m
  /// saves on the rest of its path with a non-decreasing table (f(1) per metre).
  void prepare_pairs() {
    const std::size_t n = static_cast<std::size_t>(sub_.size());
    shared_.assign(n * n, 0);
    off_path_.assign(n * n, 0.0);
    sharers_.assign(n, 0);
    for (std::size_t m = 0; m < n; ++m) {
      for (std::size_t r = 0; r < n; ++r) {
        const auto& a = sub_.paths[m];
        const auto& b = sub_.paths[r];
        std::size_t j = 0;
        while (j < a.size() && j < b.size() && a[j] == b[j]) ++j;
        shared_[m * n + r] = static_cast<int>(j);
        if (j > 0) sharers_[m] |= std::uint64_t{1} << r;
        for (std::size_t q = j; q < a.size(); ++q) off_path_[m * n + r] += game_.saving(1) * sub_.lengths[m][q];
      }
    }
  }

  /// The most m could get by leaving after slot index k, with `undecided` (a superset of)
  /// the members still free to join it: the largest platoon still possible on each edge.
  double ceiling_after(int m, int k, std::uint64_t undecided) const {
    const int end = window_end(m);
    std::uint64_t rivals = 0;
    for (std::uint64_t u = undecided & ~(std::uint64_t{1} << m); u != 0; u &= u - 1) {
      const int r = std::countr_zero(u);
      if (window_start(r) <= end) rivals |= std::uint64_t{1} << r;
    }
    double ceiling = 0;
    const auto& path = sub_.paths[static_cast<std::size_t>(m)];
    const auto& lengths = sub_.lengths[static_cast<std::size_t>(m)];
    for (std::size_t j = 0; j < path.size(); ++j) {
      ceiling +=
          game_.best_share(1 + std::popcount(sub_.users[static_cast<std::size_t>(path[j])] & rivals)) * lengths[j];
    }
    return ceiling - least_cost_after(m, k);
  }

  /// A lower bound on what m would get at some slot of its window after slot index k:
  /// however many join it there, it saves at least min f(1..n) per metre of each edge.
  double floor_after(int m, int k) const {
    if (k >= window_end(m)) return -1e308;
    double floor = 0;
    const auto& path = sub_.paths[static_cast<std::size_t>(m)];
    const auto& lengths = sub_.lengths[static_cast<std::size_t>(m)];
    for (std::size_t j = 0; j < path.size(); ++j) {
      floor += game_.worst_share(std::popcount(sub_.users[static_cast<std::size_t>(path[j])])) * lengths[j];
    }
    return floor - least_cost_after(m, k);
  }

  /// min beta_m over the slots of m's window after slot index k.
  double least_cost_after(int m, int k) const { return sub_.least_cost(m, k + 1); }

  bool at_slot(int k, std::uint64_t waiting) {
    if (k == sub_.slot_span()) return record();
    const std::uint64_t available = waiting | sub_.starts[static_cast<std::size_t>(k)];
    const std::uint64_t must = available & sub_.ends[static_cast<std::size_t>(k)];
    std::vector<int> free;
    const std::uint64_t choosing = available & ~must;
    for (int m : branch_order_) {
      if ((choosing >> m) & 1) free.push_back(m);
    }
    std::vector<std::uint64_t>& pending = pending_[static_cast<std::size_t>(k)];
    pending.assign(free.size() + 1, 0);
    for (std::size_t j = free.size(); j-- > 0;) pending[j] = pending[j + 1] | (std::uint64_t{1} << free[j]);
    for (std::uint64_t m = must; m != 0; m &= m - 1) {
      place(std::countr_zero(m), k, 1);
      slot_[static_cast<std::size_t>(std::countr_zero(m))] = k;
    }
    // The platoons at k if every free member joined: what the group can still reach.
    int* reach = reach_at(k);
    std::copy(counts_at(k), counts_at(k) + sub_.edge_count, reach);
    for (int m : free) lift(m, k, 1);
    const bool ok = choose(k, free, 0, must, available & ~must);
    for (std::uint64_t m = must; m != 0; m &= m - 1) {
      place(std::countr_zero(m), k, -1);
      slot_[static_cast<std::size_t>(std::countr_zero(m))] = -1;
    }
    return ok;
  }

  bool choose(int k, const std::vector<int>& free, std::size_t next, std::uint64_t group, std::uint64_t waiting) {
    if (next == free.size()) {
      if (watch_.count_node()) return false;
      std::vector<double>& next = best_before_[static_cast<std::size_t>(k) + 1];
      if (!consistent(k, group, next)) return true;
      if (!waiting_can_stay(k, waiting, undecided_ & ~group, next)) return true;
      const std::uint64_t saved = undecided_;
      undecided_ &= ~group;
      const bool ok = at_slot(k + 1, waiting);
      undecided_ = saved;
      return ok;
    }
    const int m = free[next];
    const std::uint64_t bit = std::uint64_t{1} << m;
    // Letting m wait is hopeless when a slot decided before k already beats the best m
    // could still find later: the whole subtree of choices below goes at once.
    const bool may_wait = best_before_[static_cast<std::size_t>(k)][static_cast<std::size_t>(m)] <=
                          ceiling_after(m, k, undecided_) + kTolerance;
    if (may_wait) {
      lift(m, k, -1);
      const bool ok =
          !waiters_can_stay(k, bit, group) || !group_can_stay(k, group) || choose(k, free, next + 1, group, waiting);
      lift(m, k, 1);
      if (!ok) return false;
    }
    place(m, k, 1);
    slot_[static_cast<std::size_t>(m)] = k;
    // Only the waiters that share an edge with m see their offer at k or their rivals change.
    const std::uint64_t decided_to_wait =
        waiting & ~bit & ~pending_[static_cast<std::size_t>(k)][next + 1] & sharers_[static_cast<std::size_t>(m)];
    const bool ok = !group_can_stay(k, bit) || !earlier_stay(k) || !waiters_can_stay(k, decided_to_wait, group | bit) ||
                    choose(k, free, next + 1, group | bit, waiting & ~bit);
    place(m, k, -1);
    slot_[static_cast<std::size_t>(m)] = -1;
    return ok;
  }

  /// With a non-decreasing table, a member of the group at slot index k gets at most what
  /// it would if every free member still undecided joined (reach_): when even that is
  /// below a decided slot's value for it, or below what any later slot of its window
  /// surely gives, no completion of the group is an NE.
  bool group_can_stay(int k, std::uint64_t group) {
    if (!nondecreasing_) return true;
    const std::vector<double>& before = best_before_[static_cast<std::size_t>(k)];
    for (std::uint64_t g = group; g != 0; g &= g - 1) {
      const int m = std::countr_zero(g);
      const double most = reachable_value(m, k);
      if (before[static_cast<std::size_t>(m)] > most + kTolerance || floor_after(m, k) > most + kTolerance) {
        return false;
      }
    }
    return true;
  }

  /// Member m's utility at slot index k if every free member still undecided joined.
  double reachable_value(int m, int k) {
    const int* reach = reach_at(k);
    const auto& path = sub_.paths[static_cast<std::size_t>(m)];
    const auto& lengths = sub_.lengths[static_cast<std::size_t>(m)];
    double most = -sub_.deviation(m, k);
    for (std::size_t j = 0; j < path.size(); ++j) most += f_[static_cast<std::size_t>(reach[path[j]] - 1)] * lengths[j];
    return most;
  }

  /// With a non-decreasing table, a member that waits at slot index k must later get at
  /// least what joining the group there gives, and the group only grows: when it cannot
  /// reach what the group so far offers it (may_reach, with only the members decided
  /// before k as caps), no completion of the group is an NE.
  bool waiters_can_stay(int k, std::uint64_t waiters, std::uint64_t group) {
    if (!nondecreasing_ || waiters == 0) return true;
    const std::vector<double>& before = best_before_[static_cast<std::size_t>(k)];
    // The group's members cap the later platoons too, at the most they may still get at k.
    for (std::uint64_t g = group; g != 0; g &= g - 1) {
      const int m = std::countr_zero(g);
      cap_stay_[static_cast<std::size_t>(m)] = reachable_value(m, k);
    }
    const std::uint64_t caps = (sub_.all & ~undecided_) | group;
    for (std::uint64_t w = waiters; w != 0; w &= w - 1) {
      const int m = std::countr_zero(w);
      const double wanted = std::max(before[static_cast<std::size_t>(m)], value(m, k, false));
      if (!may_reach(m, k, undecided_ & ~group, caps, wanted, cap_stay_)) return false;
    }
    return true;
  }

  int* reach_at(int k) {
    return reach_.data() + static_cast<std::size_t>(k) * static_cast<std::size_t>(sub_.edge_count);
  }
  void lift(int m, int k, int delta) {
    int* c = reach_at(k);
    for (int e : sub_.paths[static_cast<std::size_t>(m)]) c[e] += delta;
  }

  /// With a non-decreasing table, a member decided before slot index k gains at least what
  /// the group there so far offers it: more joiners only add. False when one already would
  /// move, so no choice of the remaining free members can give an NE.
  bool earlier_stay(int k) {
    if (!nondecreasing_) return true;
    for (std::uint64_t d = sub_.in_window[static_cast<std::size_t>(k)] & ~undecided_; d != 0; d &= d - 1) {
      const int m = std::countr_zero(d);
      if (value(m, k, false) > stay_[static_cast<std::size_t>(m)] + kTolerance) return false;
    }
    return true;
  }

  bool record() {
    // Past the list, the frontier counts far faster than one leaf per NE.
    if (static_cast<std::size_t>(out_->count) >= max_listed_ && !count_past_list_) {
      overflowed_ = true;
      return false;
    }
    LocalEquilibrium e;
    e.slots.resize(static_cast<std::size_t>(sub_.size()));
    for (int m = 0; m < sub_.size(); ++m)
      e.slots[static_cast<std::size_t>(m)] = sub_.first_slot + slot_[static_cast<std::size_t>(m)];
    // W and Phi of the sub-game from its final counts.
    double fuel = 0, deviation = 0, edge_potential = 0;
    for (int m = 0; m < sub_.size(); ++m) {
      const double beta =
          game_.deviation(sub_.vehicles[static_cast<std::size_t>(m)], e.slots[static_cast<std::size_t>(m)]);
      fuel += stay_[static_cast<std::size_t>(m)] + beta;
      deviation += beta;
    }
    for (int k = 0; k < sub_.slot_span(); ++k) {
      const int* c = counts_at(k);
      for (int e2 = 0; e2 < sub_.edge_count; ++e2) {
        if (c[e2] > 0) edge_potential += game_.potential_term(c[e2]) * sub_.edge_lengths[static_cast<std::size_t>(e2)];
      }
    }
    e.welfare = fuel - deviation;
    e.potential = edge_potential - deviation;
    out_->count += 1;
    // Of equal W, the NE a file-order search meets first; one the set held before the
    // search (the proven best) stays.
    if (e.welfare > out_->best.welfare ||
        (e.welfare == out_->best.welfare && best_found_ && canonical_less(e, out_->best))) {
      out_->best = e;
      best_found_ = true;
    }
    if (e.welfare < out_->worst.welfare ||
        (e.welfare == out_->worst.welfare && worst_found_ && canonical_less(e, out_->worst))) {
      out_->worst = e;
      worst_found_ = true;
    }
    std::vector<LocalEquilibrium>& listed = out_->listed;
    if (listed.size() < max_listed_) {
      listed.push_back(std::move(e));
    } else if (max_listed_ > 0) {
      // Counting past a full list: it keeps the max-listed first in file order.
      if (!listed_is_heap_) std::make_heap(listed.begin(), listed.end(), canonical_less);
      listed_is_heap_ = true;
      if (canonical_less(e, listed.front())) {
        std::pop_heap(listed.begin(), listed.end(), canonical_less);
        listed.back() = std::move(e);
        std::push_heap(listed.begin(), listed.end(), canonical_less);
      }
    }
    return true;
  }

  const Game& game_;
  const Subgame& sub_;
  StopWatch& watch_;
  const std::size_t max_listed_;
  const bool count_past_list_;
  const std::vector<double>& f_;  // f(m + 1) at index m
  std::vector<int> counts_;       // per slot index and local edge
  std::vector<int> reach_;        // the same with every free member still undecided joined
  // pending_[k][j]: the free members of slot index k from position j on (not decided yet).
  std::vector<std::vector<std::uint64_t>> pending_;
  std::vector<int> slot_;     // per member: slot index, -1 undecided
  std::vector<double> stay_;  // per decided member: its utility
  // Per member: stay_ once decided (set with it); at the slot being chosen, the most a
  // member of the group there may still get.
  std::vector<double> cap_stay_;
  std::uint64_t undecided_ = 0;  // members without a slot yet
  // best_before_[k][m]: m's best value at a decided slot before slot index k (m undecided).
  std::vector<std::vector<double>> best_before_;
  const bool nondecreasing_ = game_.saving_nondecreasing();
  std::vector<int> shared_;             // per pair, see prepare_pairs
  std::vector<std::uint64_t> sharers_;  // per member: the members whose paths share an edge with its
  std::vector<double> off_path_;
  std::vector<double> suffix_;
  LocalSet* out_ = nullptr;
  bool overflowed_ = false;
  bool listed_is_heap_ = false;                    // the full list kept as a heap by canonical_less
  bool best_found_ = false, worst_found_ = false;  // out_'s best and worst are this search's
  std::vector<int> branch_order_;                  // members in the order each slot decides them
  std::vector<int> cheapest_after_;                // per member and slot index, see run()
};

}  // namespace

Listing list_equilibria(const Game& game, const Subgame& sub, StopWatch& watch, std::size_t max_listed,
                        bool count_past_list, LocalSet& out) {
  SubgameSearch search(game, sub, watch, max_listed, count_past_list);
  if (search.run(out)) return Listing::finished;
  return search.overflowed() ? Listing::overflowed : Listing::stopped;
}

}  // namespace platoon
