#pragma once
/// A Lagrangian bound for the exact maximisers: relax "each member leaves at exactly one
/// slot" with a price lambda_i per member. The relaxed problem splits into one problem per
/// slot, choose any group of the members whose window holds it, which a dynamic program over
/// the road tree solves exactly for any edge term. For every lambda,
///   max over profiles of the objective  <=  sum_i lambda_i + sum_t M_t(lambda),
/// and the same holds for what any set of members still to leave can add from a slot on,
/// with the sums restricted to those members and those slots. Subgradient steps look for a
/// lambda that makes the bound tight.

#include <functional>
#include <utility>
#include <vector>

#include "model/subgames.hpp"
#include "solvers/solver.hpp"

namespace platoon {

template <class Mask>
class SlotRelaxation {
 public:
  /// `platoon_term[n]`: the objective's edge term per metre for a platoon of n (n f(n) for
  /// W, r(n) for Phi), for 0 <= n <= sub.size(). The steps stop early when `watch` says
  /// so: the bound holds for any prices.
  SlotRelaxation(const BasicSubgame<Mask>& sub, const std::vector<double>& platoon_term, StopWatch& watch);

  /// Improves the prices by subgradient steps toward `target` (a known value: the bound
  /// cannot go below it). Keeps the best prices found. After each step `repair` gets the
  /// relaxed solution as a slot index per member (-1 where no slot chose it; the last
  /// slot that did otherwise) and returns the value of a profile made from it, which
  /// raises the target when it is better.
  void optimise(double target, int iterations, const std::function<double(const std::vector<int>&)>& repair);

  /// The bound on what the members on the lanes `remaining` at slot index k, with every
  /// member whose window opens later, can add from slot index k on.
  double bound(int k, Mask remaining) const;
  /// The bound on the whole sub-game.
  double total_bound() const;
  /// Sum of the prices of the members whose windows open after slot index t.
  double later_price(int t) const { return later_prices_[static_cast<std::size_t>(t)]; }
  /// At slot index t with a group already there (its counts per local edge), the most the
  /// `optional` members can add by joining, each charged its deviation and its price:
  /// max over subsets J of [edge terms gained - sum over J of (beta + price)].
  double forced_increment(int t, Mask optional, const std::vector<int>& counts);
  /// The price of member m.
  double price(int m) const { return best_prices_[static_cast<std::size_t>(m)]; }
  /// sum over slot indices t >= k of M_t at the best prices.
  double slots_from(int k) const { return best_suffix_[static_cast<std::size_t>(k)]; }

 private:
  /// M_t(prices) and the group that attains it (as a lane mask at t).
  double solve_slot(int t, Mask& chosen);
  /// Sorts the members at slot index t on the lanes `allowed` by where their paths end.
  void gather(int t, Mask allowed);
  /// Best value of each number of gathered members taken in the subtree of local edge e;
  /// `record`: also how many each child gives (for take).
  void solve_edge(int e, bool record);
  void take(int e, int count, Mask& chosen) const;

  const BasicSubgame<Mask>& sub_;
  const std::vector<double>& term_;
  StopWatch& watch_;
  std::vector<int> parent_;                 // per local edge, -1 at the origin
  std::vector<std::vector<int>> children_;  // per local edge
  std::vector<int> roots_;
  std::vector<int> end_edge_;    // per member: the local edge its path ends on
  std::vector<double> lengths_;  // per local edge

  const std::vector<int>* offsets_ = nullptr;  // counts already at each edge (forced_increment)
  std::vector<double> prices_;
  std::vector<double> best_prices_;
  std::vector<double> best_suffix_;   // per slot index, plus one 0 at the end
  std::vector<double> later_prices_;  // per slot index, see later_price
  double best_total_ = 1e308;

  // Per edge: best value by count; per edge and child: how many that child gives, by count.
  std::vector<std::vector<double>> best_;
  // Per edge, the gathered members ending there with their costs (deviation and price),
  // cheapest first once solve_edge has sorted them.
  std::vector<std::vector<std::pair<double, int>>> own_order_;
  bool sorted_ = false;  // gather took the members in by_cost_'s order
  std::vector<std::vector<std::vector<int>>> split_;
  std::vector<double> current_, merged_;   // solve_edge's buffers
  std::vector<std::vector<int>> by_cost_;  // per slot index once the prices are final: its members, cheapest first
};

}  // namespace platoon
