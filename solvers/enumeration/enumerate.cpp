#include "solvers/enumeration/enumerate.hpp"

#include <algorithm>
#include <bit>
#include <climits>
#include <cmath>

#include "model/evaluation.hpp"
#include "model/exact_payoffs.hpp"
#include "model/subgames.hpp"
#include "solvers/best_response/best_response.hpp"
#include "solvers/enumeration/equilibrium_frontier.hpp"
#include "solvers/exact/exact.hpp"
#include "solvers/report_format.hpp"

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

/// The sub-game's exact count and its best and worst NE by the frontier program (its
/// width already checked), into `set`; what `set` lists already stays (the listing search
/// gave up after max_listed NE), otherwise the best NE stands for the sub-game in listed
/// products. False when a limit stopped it.
bool count_over_frontier(const Game& game, const std::vector<int>& group, const std::vector<SlotRange>& windows,
                         StopWatch& watch, std::size_t max_listed, LocalSet& set) {
  const Subgame sub = make_subgame(game, group, true, windows);
  FrontierEquilibria counted;
  if (!count_equilibria(game, sub, watch, counted)) return false;
  set.count = counted.count.approximate();
  set.exact = counted.count;
  if (!counted.count.is_zero()) {
    set.best = counted.best;
    set.worst = counted.worst;
    if (max_listed > 0 && set.listed.empty()) set.listed.push_back(counted.best);
  }
  return true;
}

/// A listed sub-game whose frontier is at most this wide and which has more than
/// max-listed NE is counted over the frontier once the list is full (widths measured:
/// 8-12 on the hub day's sub-games, 14-17 on N = 20 in alpha 1500).
constexpr int kHandOverWidth = 12;

/// W of the members of `group` alone in an evaluated profile: an independent sub-game's
/// share of W (their utilities depend on no one else).
double group_welfare(const Evaluation& ev, const std::vector<int>& group) {
  double welfare = 0;
  for (int v : group) welfare += ev.utilities[static_cast<std::size_t>(v)];
  return welfare;
}

/// The share of the time left that branch and bound may take; the count gets the rest (and
/// whatever branch and bound leaves). On the hub day (seed 1) it takes 6 s, the count's
/// lower bound comes from the narrow sub-games in under a second, and no time limit lets
/// the count finish the long chains.
constexpr double kBestShare = 0.75;

/// Under a time limit, the most of the time left one sub-game may take in the first round
/// of in_rounds.
constexpr double kRoundShare = 0.25;

/// How a search of one sub-game under a stop watch ended.
enum class Searched { finished, stopped, fatal };

/// Runs `search(g, w)` on the sub-games of `order` under the stop watch `w`, which may
/// stop it (`stopped`); `fatal` ends every search at once. Without a time limit each runs
/// under `watch` until the first is stopped. With one, a first round gives each at most
/// kRoundShare of the time left under its own watch, so that a sub-game that cannot finish
/// does not keep the ones after it from being searched (the hub day, seed 3: the count
/// stopped in its first wide chain with a lower bound of 1); those it stopped are searched
/// again, in the same order, with all the time left. When a limit other than a first
/// round's own time stops a search, `stopped` is marked with it and the rest are not
/// searched; a `fatal` search marks it itself.
template <class Search>
void in_rounds(const std::vector<std::size_t>& order, StopWatch& watch, const std::atomic<bool>* cancel,
               Result& stopped, Search search) {
  const auto stop = [&](const StopWatch& why) { mark_stopped(stopped, why); };
  // Without a time limit there is no first round: every sub-game goes to the last loop.
  const bool timed = watch.limits().time_seconds > 0;
  std::vector<std::size_t> again = timed ? std::vector<std::size_t>{} : order;
  for (std::size_t at = 0; timed && at < order.size(); ++at) {
    const std::size_t g = order[at];
    const double left = std::max(watch.limits().time_seconds - watch.seconds(), 1e-3);
    const std::int64_t nodes_left =
        watch.limits().nodes > 0 ? std::max<std::int64_t>(1, watch.limits().nodes - watch.nodes()) : 0;
    StopWatch own(Limits{kRoundShare * left, nodes_left, watch.limits().memory_bytes}, cancel);
    const Searched how = search(g, own);
    watch.add_nodes(own.nodes());
    if (how == Searched::fatal) return;
    if (how == Searched::finished) continue;
    if (watch.should_stop()) return stop(watch);
    if (own.reason() != StopReason::time_limit) return stop(own);
    again.push_back(g);
  }
  for (const std::size_t g : again) {
    const Searched how = search(g, watch);
    if (how == Searched::stopped) stop(watch);
    if (how != Searched::finished) return;
  }
}

/// The best NE of every sub-game whose frontier the count takes, narrow first, by branch
/// and bound from the best of the `known` NE's restrictions (best_equilibrium), into
/// sets[g] with best_proven, within kBestShare of the time left. Not in rounds
/// (in_rounds): on the hub day, seed 1, the 493-truck chain needs 5.7 s of the 7.5 s, and
/// a first round's quarter of it only spends what it then lacks.
void prove_best_equilibria(const Game& game, const std::vector<std::vector<int>>& groups,
                           const std::vector<std::vector<SlotRange>>& group_windows,
                           const std::vector<FrontierWidth>& widths, const std::vector<std::size_t>& order,
                           const std::vector<Evaluation>& known, StopWatch& watch, const std::atomic<bool>* cancel,
                           std::vector<LocalSet>& sets) {
  const double left = watch.limits().time_seconds - watch.seconds();
  if (left <= 0) return;
  StopWatch share(Limits{kBestShare * left, 0, watch.limits().memory_bytes}, cancel);
  for (const std::size_t g : order) {
    if (widths[g].width > kMaxFrontier) continue;
    double floor = -1e308;
    for (const Evaluation& ev : known) floor = std::max(floor, group_welfare(ev, groups[g]));
    const Subgame sub = make_subgame(game, groups[g], true, group_windows[g]);
    std::optional<LocalEquilibrium> best;
    if (!best_equilibrium(game, sub, floor, share, best)) break;
    if (best) sets[g].best = std::move(*best);
    sets[g].best_proven = true;
  }
  watch.add_nodes(share.nodes());
}

/// Every sub-game searched as far as the limits allow (in rounds under a time limit,
/// in_rounds); `result` says whether one was cut. A listed sub-game with more than
/// max_listed NE is counted over the frontier instead when its frontier is narrow
/// (kHandOverWidth). Vehicle i searches windows[i] only. With `known` NE every sub-game's
/// best NE is proven first (prove_best_equilibria).
std::vector<LocalSet> search_subgames(const Game& game, const std::vector<std::vector<int>>& groups,
                                      const std::vector<SlotRange>& windows, StopWatch& watch, std::size_t max_listed,
                                      std::int64_t count_from, const std::vector<Evaluation>& known,
                                      const std::atomic<bool>* cancel, Result& result) {
  std::vector<LocalSet> sets(groups.size());
  // Narrow sub-games first: when a limit stops the search it stops in the hardest, and
  // every one searched before it multiplies the count's lower bound.
  std::vector<FrontierWidth> widths(groups.size());
  std::vector<std::vector<SlotRange>> group_windows(groups.size());
  std::vector<std::size_t> order(groups.size());
  for (std::size_t g = 0; g < groups.size(); ++g) {
    group_windows[g] = windows_of(windows, groups[g]);
    widths[g] = frontier_width(group_windows[g]);
    order[g] = g;
  }
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return std::pair(widths[a].width, groups[a].size()) < std::pair(widths[b].width, groups[b].size());
  });
  if (!known.empty()) prove_best_equilibria(game, groups, group_windows, widths, order, known, watch, cancel, sets);
  // A stopped search's best is only what it saw: the proven one stays. A search that
  // starts again (the second round) starts from what was proven.
  const std::vector<LocalSet> proven = sets;
  const auto keep_proven = [&](std::size_t g) {
    if (sets[g].best_proven && proven[g].best.welfare > sets[g].best.welfare) sets[g].best = proven[g].best;
  };
  const auto search = [&](std::size_t g, StopWatch& w) {
    LocalSet set = proven[g];
    bool done = false;
    if (static_cast<std::int64_t>(groups[g].size()) >= count_from ||
        static_cast<int>(groups[g].size()) > kMaxSubgameVehicles) {
      if (widths[g].width > kMaxFrontier) {
        result.stop = StopReason::size_cap;
        result.message = frontier_message(game, groups[g].size(), widths[g]);
        return Searched::fatal;
      }
      done = count_over_frontier(game, groups[g], group_windows[g], w, max_listed, set);
    } else {
      const Subgame sub = make_subgame(game, groups[g], false, group_windows[g]);
      // Past the list a narrow frontier counts far faster than the listing, leaf by leaf
      // (the hub day's 400 trucks: 1.2 s against 64 s); a wide one can be far slower
      // (N = 20 in alpha 1500, seed 6, width 17: 20 s against 1 s).
      const bool hand_over = widths[g].width <= kHandOverWidth;
      SubgameSearch listing(game, sub, w, max_listed, /*count_past_list=*/!hand_over);
      done = listing.run(set) ||
             (listing.overflowed() && count_over_frontier(game, groups[g], group_windows[g], w, max_listed, set));
    }
    // A stopped search saw part of the sub-game: of two tries the one that saw more stays
    // (the second round may have less time than the first had), with the best and the
    // worst NE either saw.
    if (!done && set.count < sets[g].count) {
      if (set.best.welfare > sets[g].best.welfare) sets[g].best = std::move(set.best);
      if (set.worst.welfare < sets[g].worst.welfare) sets[g].worst = std::move(set.worst);
    } else {
      sets[g] = std::move(set);
    }
    keep_proven(g);
    return done ? Searched::finished : Searched::stopped;
  };
  in_rounds(order, watch, cancel, result, search);
  return sets;
}

/// For each edge of member k's path (origin first), how many other members `slots` puts
/// at `slot` on it.
std::vector<int> others_on_path(const Game& game, const std::vector<int>& members, const std::vector<int>& slots,
                                std::size_t k, int slot) {
  std::vector<int> others;
  for (int e : game.path(members[k])) {
    int count = 0;
    for (std::size_t j = 0; j < members.size(); ++j) {
      if (j != k && slots[j] == slot && game.network().on_path(e, game.vehicle(members[j]).destination)) ++count;
    }
    others.push_back(count);
  }
  return others;
}

/// A member's value of `slot` with the other members where `slots` puts them: the sum
/// over its path of f(others there + 1) d(e), less its deviation cost, in doubles by the
/// sum every solver uses.
double member_value(const Game& game, const std::vector<int>& members, const std::vector<int>& slots, std::size_t k,
                    int slot) {
  const int i = members[k];
  const std::vector<double>& f = game.marginals(Objective::utility);
  const std::vector<int> others = others_on_path(game, members, slots, k, slot);
  const auto path = game.path(i);
  double value = 0;
  for (std::size_t e = 0; e < path.size(); ++e)
    value += f[static_cast<std::size_t>(others[e])] * game.edge_length(path[e]);
  return value - game.deviation(i, slot);
}

/// The same in rationals of the file's decimals.
Rational exact_member_value(const Game& game, const ExactPayoffs& exact, const std::vector<int>& members,
                            const std::vector<int>& slots, std::size_t k, int slot) {
  const int i = members[k];
  const std::vector<int> others = others_on_path(game, members, slots, k, slot);
  const auto path = game.path(i);
  Rational value = -exact.deviation(i, slot);
  for (std::size_t e = 0; e < path.size(); ++e) value += exact.saving(path[e], others[e] + 1);
  return value;
}

/// Whether no member gains anything, exactly, by a move. Doubles decide where a move
/// loses more than the tolerance (their rounding is far smaller); rationals decide the
/// rest, counted in `decisions.fallbacks`.
bool exact_equilibrium(const Game& game, const ExactPayoffs& exact, const std::vector<int>& members,
                       const std::vector<int>& slots, ExactDecisions& decisions) {
  for (std::size_t k = 0; k < members.size(); ++k) {
    const int i = members[k];
    const double now = member_value(game, members, slots, k, slots[k]);
    ++decisions.decisions;
    bool fell_back = false;
    for (int t = game.first_slot(i); t <= game.last_slot(i); ++t) {
      if (t == slots[k] || member_value(game, members, slots, k, t) - now <= -kTolerance) continue;
      if (!fell_back) ++decisions.fallbacks;
      fell_back = true;
      if (exact_member_value(game, exact, members, slots, k, t) >
          exact_member_value(game, exact, members, slots, k, slots[k])) {
        return false;
      }
    }
  }
  return true;
}

/// Arithmetic `exact`: every listed NE of every sub-game checked again in rationals, and
/// those a move improves exactly dropped (they were NE only within the tolerance). Exact
/// NE are always among the listed ones: their gains are at most the doubles' rounding.
/// Needs every NE listed; otherwise stops with size-cap and says why.
void keep_exact_equilibria(const Game& game, const std::vector<std::vector<int>>& groups, std::vector<LocalSet>& sets,
                           Result& result, ExactDecisions& decisions) {
  const ExactPayoffs exact(game);
  for (std::size_t g = 0; g < groups.size() && result.stop == StopReason::none; ++g) {
    LocalSet& set = sets[g];
    if (set.exact || static_cast<double>(set.listed.size()) != set.count) {
      result.stop = StopReason::size_cap;
      result.message = "arithmetic exact checks every NE of a sub-game, but the sub-game of " +
                       std::to_string(groups[g].size()) + " vehicles has " +
                       (set.exact ? set.exact->text() + " (counted over the frontier)" : format_number(set.count)) +
                       ", of which " + std::to_string(set.listed.size()) + " are listed (raise max-listed)";
      return;
    }
    std::vector<LocalEquilibrium> kept;
    for (LocalEquilibrium& e : set.listed) {
      if (exact_equilibrium(game, exact, groups[g], e.slots, decisions)) {
        kept.push_back(std::move(e));
      } else {
        ++decisions.dropped;
      }
    }
    set.listed = std::move(kept);
    set.count = static_cast<double>(set.listed.size());
    set.best = LocalEquilibrium{{}, -1e308, 0};
    set.worst = LocalEquilibrium{{}, 1e308, 0};
    for (const LocalEquilibrium& e : set.listed) {
      if (e.welfare > set.best.welfare) set.best = e;
      if (e.welfare < set.worst.welfare) set.worst = e;
    }
  }
}

/// The product of the sub-games' lists, when it is small enough to list.
void list_products(const Game& game, const std::vector<std::vector<int>>& groups, const std::vector<LocalSet>& sets,
                   std::size_t max_listed, const Hooks& hooks, EquilibriumSummary& summary) {
  std::vector<std::size_t> pick(groups.size(), 0);
  for (;;) {
    Equilibrium e;
    e.profile = game.preferred_profile();
    for (std::size_t g = 0; g < groups.size(); ++g) {
      const LocalEquilibrium& local = sets[g].listed[pick[g]];
      for (std::size_t k = 0; k < groups[g].size(); ++k)
        e.profile[static_cast<std::size_t>(groups[g][k])] = local.slots[k];
      e.welfare += local.welfare;
      e.potential += local.potential;
    }
    if (hooks.on_equilibrium) hooks.on_equilibrium(e);
    summary.equilibria.push_back(std::move(e));
    if (summary.equilibria.size() >= max_listed) return;
    std::size_t g = 0;
    while (g < groups.size() && ++pick[g] == sets[g].listed.size()) pick[g++] = 0;
    if (g == groups.size()) return;
  }
}

/// The W* program's settings. A frontier the NE searches refuse is refused by the program
/// too, at once (on a day of thousands the wide program runs for minutes), unless a time
/// limit bounds the wait: then the program, up to its own cap, has the time, and its W* and
/// bound tighten the bounds on PoA and PoS (10,000 trucks in a day, 60 s: PoS <= 1.042 and
/// PoA >= 1.038 against 1.249 and 1 from the cooperative sweep and the plain bound). With
/// `exact`, W* is exact too: PoA and PoS of exact NE.
DpSettings optimum_settings(bool time_limited, bool exact) {
  DpSettings settings;
  settings.lanes_at_most = time_limited ? kMaxProgramFrontier : kMaxFrontier;
  settings.exact_arithmetic = exact;
  return settings;
}

Result solve_enumerate(const Game& game, const Options& options, const Hooks& hooks) {
  StopWatch watch(options.limits, hooks.cancel);
  const std::size_t max_listed = static_cast<std::size_t>(options.values.get_integer("max-listed"));
  Result result;
  // No NE puts a vehicle where a move certainly gains more than the tolerance: those slots
  // are left out of the search (and a move to one never needs checking).
  const std::vector<SlotRange> windows = admissible_windows(game, Objective::utility);
  const std::vector<std::vector<int>> groups = independent_subgames(game, windows);
  // Under a time limit W* comes first: a count stopped by the limit would leave W* no time
  // (the hub day, 60 s: W* unproven, PoS <= 1.85), and W* is what every bound on PoA and
  // PoS divides. Its profile also starts the dynamics that stand in for stopped groups.
  const bool exact = options.values.get_string("arithmetic") == "exact";
  std::optional<Maximum> optimum;
  if (watch.limits().time_seconds > 0)
    optimum = maximise(game, ExactObjective::welfare, watch, nullptr, optimum_settings(true, exact));
  // NE of best response stand in where a search stops: from s = t, and from W*'s profile
  // when it is known (the best NE is usually near it). Under a time limit they come first:
  // they are the floor from which every sub-game's best NE is proven before the count,
  // so that PoS is exact even where the count stops (arithmetic exact needs every NE
  // listed: not there).
  StopWatch unlimited(Limits{0, 0, 0}, nullptr);
  std::vector<Profile> known;
  const auto add_stand_ins = [&] {
    if (!known.empty()) return;
    known.push_back(sweep_dynamics(game, Objective::utility, unlimited).profile);
    if (optimum) known.push_back(sweep_dynamics(game, Objective::utility, unlimited, &optimum->profile).profile);
  };
  std::vector<Evaluation> floors;
  if (watch.limits().time_seconds > 0 && !exact) {
    add_stand_ins();
    for (const Profile& p : known) floors.push_back(evaluate(game, p));
  }
  std::vector<LocalSet> sets =
      search_subgames(game, groups, windows, watch, max_listed, options.values.get_integer("frontier-from"), floors,
                      hooks.cancel, result);
  // A limit that stopped W* left the count nothing: say so, and where W* stopped.
  if (optimum && !optimum->proven && optimum->stop != StopReason::size_cap && result.stop == optimum->stop)
    result.message = optimum->message + "; W* comes first under a time limit, and the count had no time left";
  auto summary = std::make_shared<EquilibriumSummary>();
  if (exact && result.stop == StopReason::none) {
    summary->exact_decisions = ExactDecisions{};
    keep_exact_equilibria(game, groups, sets, result, *summary->exact_decisions);
  }
  // A sub-game of a potential game has at least one NE: a stopped search still counts 1,
  // and the stand-ins stand in for the groups it found none of; where the search stopped
  // also best response from every vehicle at its earliest and at its latest slot (spread
  // apart, best response ends in smaller platoons: on the hub day, seed 1, PoA >= 1.119
  // against 1.067 from the two others; a beam of 300 states per slot through the frontier
  // count, tried, gave 1.118 in 11 s, and with 100 states it lost every path).
  if (result.stop != StopReason::none ||
      std::any_of(sets.begin(), sets.end(), [](const LocalSet& set) { return set.count == 0; })) {
    add_stand_ins();
    if (result.stop != StopReason::none) {
      Profile earliest(static_cast<std::size_t>(game.vehicle_count()));
      Profile latest = earliest;
      for (int i = 0; i < game.vehicle_count(); ++i) {
        earliest[static_cast<std::size_t>(i)] = game.first_slot(i);
        latest[static_cast<std::size_t>(i)] = game.last_slot(i);
      }
      known.push_back(sweep_dynamics(game, Objective::utility, unlimited, &earliest).profile);
      known.push_back(sweep_dynamics(game, Objective::utility, unlimited, &latest).profile);
    }
  }
  const std::optional<Profile> best = join_equilibria(game, groups, sets, true, max_listed, hooks, watch, result,
                                                      *summary, known, optimum ? &*optimum : nullptr);
  result.profile = best ? *best : known.front();
  // A stopped maximiser's "best known" W* is at least the NE being returned.
  if (!summary->optimum_proven)
    summary->social_optimum = std::max(summary->social_optimum, evaluate(game, result.profile).welfare);
  result.status = result.stop == StopReason::none ? Status::optimal : Status::limit_reached;
  result.report = std::move(summary);
  result.stats.nodes = watch.nodes();
  result.stats.seconds = watch.seconds();
  return result;
}

}  // namespace

std::optional<Profile> join_equilibria(const Game& game, const std::vector<std::vector<int>>& groups,
                                       const std::vector<LocalSet>& sets, bool at_least_one, std::size_t max_listed,
                                       const Hooks& hooks, StopWatch& watch, Result& result,
                                       EquilibriumSummary& summary, const std::vector<Profile>& known,
                                       const Maximum* known_optimum) {
  summary.complete = result.stop == StopReason::none;
  summary.best_proven =
      std::all_of(sets.begin(), sets.end(), [&](const LocalSet& set) { return summary.complete || set.best_proven; });
  summary.count = 1;
  bool any_missing = false, stood_in = false;
  // The known NE count only where the search was stopped.
  std::vector<Evaluation> known_evaluations;
  if (!summary.complete) {
    for (const Profile& p : known) known_evaluations.push_back(evaluate(game, p));
  }
  Profile best = game.preferred_profile();
  Profile worst = best;
  for (std::size_t g = 0; g < groups.size(); ++g) {
    const LocalSet& set = sets[g];
    const double factor = summary.complete || !at_least_one ? set.count : std::max(1.0, set.count);
    summary.count *= factor;
    if (set.exact && !(set.exact->is_zero() && !summary.complete && at_least_one)) {
      // Counted sub-games can pass 2^64: never through a double.
      summary.exact_count.multiply(*set.exact);
    } else {
      summary.exact_count.multiply(static_cast<std::uint64_t>(factor));
    }
    if (set.count == 0 && known_evaluations.empty()) {
      any_missing = true;
      continue;
    }
    stood_in = stood_in || set.count == 0;
    // A stopped search's best and worst are only those it saw: a known NE's restriction
    // (an NE of the group) may be better or worse, and stands in where none was seen.
    const Profile* best_from = nullptr;
    const Profile* worst_from = nullptr;
    double best_welfare = set.count == 0 && !set.best_proven ? -1e308 : set.best.welfare;
    double worst_welfare = set.count == 0 ? 1e308 : set.worst.welfare;
    for (std::size_t j = 0; j < known_evaluations.size(); ++j) {
      const double welfare = group_welfare(known_evaluations[j], groups[g]);
      if (welfare > best_welfare || (best_from == nullptr && set.best.slots.empty())) {
        best_welfare = welfare;
        best_from = &known[j];
      }
      if (welfare < worst_welfare || (set.count == 0 && worst_from == nullptr)) {
        worst_welfare = welfare;
        worst_from = &known[j];
      }
    }
    for (std::size_t k = 0; k < groups[g].size(); ++k) {
      const auto v = static_cast<std::size_t>(groups[g][k]);
      best[v] = best_from != nullptr ? (*best_from)[v] : set.best.slots[k];
      worst[v] = worst_from != nullptr ? (*worst_from)[v] : set.worst.slots[k];
    }
  }
  // Products of listed sub-game NE are NE: list the first max_listed of them.
  if (!any_missing && !stood_in && max_listed > 0) list_products(game, groups, sets, max_listed, hooks, summary);
  summary.listed_all = summary.complete && summary.count == static_cast<double>(summary.equilibria.size());

  // Unless given, W* now, with the best NE as its incumbent (the best NE is within PoS of
  // W*: a far better one than the cooperative sweep).
  const Maximum optimum =
      known_optimum != nullptr
          ? *known_optimum
          : maximise(game, ExactObjective::welfare, watch, any_missing ? nullptr : &best,
                     optimum_settings(watch.limits().time_seconds > 0, summary.exact_decisions.has_value()));
  summary.social_optimum = optimum.value;
  summary.optimum_proven = optimum.proven;
  if (result.stop == StopReason::none && !optimum.proven) {
    result.stop = optimum.stop;
    result.message = optimum.message;
  }
  if (any_missing) return std::nullopt;
  // Figures of whole profiles are recomputed from scratch, as every reported figure is.
  summary.best_welfare = evaluate(game, best).welfare;
  summary.worst_welfare = evaluate(game, worst).welfare;
  summary.worst = worst;
  if (summary.complete && optimum.proven) {
    summary.price_of_anarchy = welfare_ratio(optimum.value, summary.worst_welfare);
    summary.price_of_stability = welfare_ratio(optimum.value, summary.best_welfare);
  } else {
    // The worst NE's W is at most the worst known's, the best NE's at least the best known's.
    // W* is at least the best known NE's W, whatever the maximiser had time for.
    const double optimum_at_least = std::max(optimum.value, summary.best_welfare);
    if (summary.worst_welfare > 0) summary.price_of_anarchy_at_least = optimum_at_least / summary.worst_welfare;
    if (summary.best_proven && optimum.proven) {
      summary.price_of_stability = welfare_ratio(optimum.value, summary.best_welfare);
    } else if (summary.best_welfare > 0) {
      summary.price_of_stability_at_most = optimum.bound / summary.best_welfare;
    }
  }
  return best;
}

std::optional<double> welfare_ratio(double optimum, double welfare) {
  if (welfare > 0) return optimum / welfare;
  if (std::abs(optimum) <= kTolerance) return 1.0;
  return std::nullopt;
}

void EquilibriumSummary::write_json(const Game& game, nlohmann::ordered_json& out) const {
  using Json = nlohmann::ordered_json;
  Json list = Json::array();
  for (const Equilibrium& e : equilibria) {
    list.push_back(
        {{"departures", departures_json(game, e.profile)}, {"welfare", e.welfare}, {"potential", e.potential}});
  }
  out["equilibria"] = std::move(list);
  out["equilibria_listed"] = listed_all;
  out["equilibrium_count"] = count_json(exact_count);
  out["equilibrium_count_exact"] = complete;
  out["social_optimum"] = social_optimum;
  out["social_optimum_proven"] = optimum_proven;
  out["price_of_anarchy"] = price_of_anarchy ? Json(*price_of_anarchy) : Json(nullptr);
  out["price_of_stability"] = price_of_stability ? Json(*price_of_stability) : Json(nullptr);
  if (price_of_anarchy_at_least) out["price_of_anarchy_at_least"] = *price_of_anarchy_at_least;
  if (price_of_stability_at_most) out["price_of_stability_at_most"] = *price_of_stability_at_most;
  if (exact_decisions) {
    out["exact_arithmetic"] = {{"decisions", exact_decisions->decisions},
                               {"fallbacks", exact_decisions->fallbacks},
                               {"dropped", exact_decisions->dropped}};
  }
}

std::vector<std::string> EquilibriumSummary::csv_columns() {
  return {"equilibrium_count",    "equilibrium_count_exact",    "poa",          "pos",         "worst_welfare",
          "worst_fuel_saving",    "worst_non_platooning_share", "poa_at_least", "pos_at_most", "social_optimum",
          "social_optimum_proven"};
}

std::vector<std::string> EquilibriumSummary::csv_cells(const Game& game) const {
  std::vector<std::string> cells{exact_count.text(), complete ? "true" : "false",
                                 price_of_anarchy ? format_number(*price_of_anarchy) : "",
                                 price_of_stability ? format_number(*price_of_stability) : ""};
  if (worst.empty()) {
    cells.insert(cells.end(), 3, "");
  } else {
    const Evaluation ev = evaluate(game, worst);
    cells.push_back(format_number(ev.welfare));
    cells.push_back(format_number(ev.fuel_saving));
    cells.push_back(format_number(ev.non_platooning_share));
  }
  // A stopped search's bounds, for studies that reach past what the count finishes.
  cells.push_back(price_of_anarchy_at_least ? format_number(*price_of_anarchy_at_least) : "");
  cells.push_back(price_of_stability_at_most ? format_number(*price_of_stability_at_most) : "");
  // W* for the study's comparisons of every solver against it (study/comparisons.cpp).
  cells.push_back(format_number(social_optimum));
  cells.push_back(optimum_proven ? "true" : "false");
  return cells;
}

void EquilibriumSummary::write_text(const Game&, std::ostream& out) const {
  out << "pure NE  " << exact_count.text() << (complete ? "" : " at least (the search was stopped)") << ", "
      << equilibria.size() << " listed\n";
  out << "W*       " << format_number(social_optimum) << " $" << (optimum_proven ? "" : " (best known, not proven)")
      << "\n";
  if (!worst.empty()) {
    const char* which = complete      ? ""
                        : best_proven ? " (the best proven, the worst known)"
                                      : " (the best and worst known)";
    out << "best NE  W = " << format_number(best_welfare) << " $, worst NE W = " << format_number(worst_welfare) << " $"
        << which << "\n";
  }
  auto ratio = [](const std::optional<double>& r) { return r ? format_number(*r) : std::string("not known"); };
  const char* given = complete && optimum_proven ? ""
                      : price_of_stability
                          ? " (PoA given only when every NE was seen; PoS exact: W* and the best NE are proven)"
                          : " (given only when every NE was seen and W* is proven)";
  out << "PoA      " << ratio(price_of_anarchy) << ", PoS " << ratio(price_of_stability) << given << "\n";
  if (price_of_anarchy_at_least || price_of_stability_at_most) {
    out << "bounds   PoA >= " << ratio(price_of_anarchy_at_least);
    if (!price_of_stability) out << ", PoS <= " << ratio(price_of_stability_at_most);
    out << " (from the best and worst NE known)\n";
  }
  if (exact_decisions) {
    out << "exact    " << exact_decisions->decisions << " NE decisions, " << exact_decisions->fallbacks
        << " in rationals (near-ties), " << exact_decisions->dropped << " NE within the tolerance only, dropped\n";
  }
}

std::vector<Profile> EquilibriumSummary::claimed_equilibria() const {
  std::vector<Profile> out;
  for (const Equilibrium& e : equilibria) out.push_back(e.profile);
  if (!worst.empty()) out.push_back(worst);
  return out;
}

SolverEntry enumerate_solver() {
  SolverEntry entry;
  entry.name = "enumerate";
  entry.description = "every pure NE, with W*, the price of anarchy and of stability";
  entry.exact = true;
  entry.profile_is_equilibrium = true;
  entry.options = {{"max-listed",
                    "most equilibria listed in the solution (all are counted)",
                    OptionSpec::Type::integer,
                    static_cast<std::int64_t>(kMaxListedEquilibria),
                    0,
                    1e7,
                    {}},
                   {"frontier-from",
                    "sub-games of at least this many vehicles are counted over the frontier (exact count, best and "
                    "worst NE; one listed) instead of listed; always above 64",
                    OptionSpec::Type::integer,
                    kCountFrom,
                    0,
                    1e9,
                    {}},
                   {"arithmetic",
                    "how NE are decided: tolerance (no move gains more than 1e-9 in doubles) or exact (no move "
                    "gains at all, in rationals of the file's decimals, as Gambit decides; needs every NE listed)",
                    OptionSpec::Type::choice,
                    std::string("tolerance"),
                    0,
                    0,
                    {"tolerance", "exact"}}};
  entry.csv_columns = EquilibriumSummary::csv_columns();
  entry.entry = solve_enumerate;
  return entry;
}

}  // namespace platoon
