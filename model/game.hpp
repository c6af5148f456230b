#pragma once
/// The platoon matching game built from an instance: slots, action sets, paths and the
/// tables of f, r and n f(n) that every solver reads.

#include <span>
#include <string>
#include <vector>

#include "model/instance.hpp"

namespace platoon {

/// SPEC §2: a change of action is an improvement only if it gains more than this.
inline constexpr double kTolerance = 1e-9;

/// One slot index per vehicle, in file order. Slots index Game::slots().
using Profile = std::vector<int>;

/// What a vehicle maximises when it moves with the others fixed: its own utility
/// (best response, Algorithm 1) or the welfare W (cooperative local search).
enum class Objective { utility, welfare };

class Game {
 public:
  explicit Game(Instance instance);

  const Instance& instance() const { return instance_; }
  const RoadTree& network() const { return instance_.network; }
  const Vehicle& vehicle(int i) const { return instance_.vehicles[static_cast<std::size_t>(i)]; }
  int vehicle_count() const { return static_cast<int>(instance_.vehicles.size()); }

  /// The distinct preferred times, ascending.
  const std::vector<double>& slots() const { return slots_; }
  int slot_count() const { return static_cast<int>(slots_.size()); }
  double slot_time(int slot) const { return slots_[static_cast<std::size_t>(slot)]; }
  /// Slot index of a time, or -1 when the time is not a slot.
  int find_slot(double time) const;

  /// S_i is the contiguous range [first_slot(i), last_slot(i)]; it holds preferred_slot(i).
  int first_slot(int i) const { return actions_[static_cast<std::size_t>(i)].first; }
  int last_slot(int i) const { return actions_[static_cast<std::size_t>(i)].last; }
  int preferred_slot(int i) const { return actions_[static_cast<std::size_t>(i)].preferred; }
  int action_count(int i) const { return last_slot(i) - first_slot(i) + 1; }
  bool allows(int i, int slot) const { return first_slot(i) <= slot && slot <= last_slot(i); }

  /// P(i): the edges from the origin to i's destination, origin side first.
  std::span<const int> path(int i) const;
  /// d(e) for the edges of P(i), in the same order.
  std::span<const double> path_lengths(int i) const;
  double path_length(int i) const { return network().path_length(vehicle(i).destination); }
  /// Which edge out of the origin i takes (index into RoadTree::root_edges()).
  int root_branch(int i) const { return network().root_branch(vehicle(i).destination); }
  double edge_length(int edge) const { return network().length(edge); }

  /// beta_i(slot).
  double deviation(int i, int slot) const { return instance_.deviation->cost(slot_time(slot), vehicle(i).preferred); }
  /// f(n) for 0 <= n <= N (f(0) = 0).
  double saving(int n) const { return saving_[static_cast<std::size_t>(n)]; }
  /// r(n) = f(1) + ... + f(n), the potential's edge term (SPEC §1 (fix)).
  double potential_term(int n) const { return potential_term_[static_cast<std::size_t>(n)]; }
  /// n f(n), the total saving per metre of a platoon of n.
  double welfare_term(int n) const { return static_cast<double>(n) * saving(n); }
  /// h(m): what one edge of length 1 is worth to a vehicle joining m others on it, for
  /// the objective: f(m + 1) for the utility, (m+1) f(m+1) - m f(m) for the welfare.
  const std::vector<double>& marginals(Objective objective) const {
    return objective == Objective::utility ? utility_marginal_ : welfare_marginal_;
  }
  /// max_m h(m) over 0 <= m < N: bounds what any slot can be worth per metre.
  double marginal_max(Objective objective) const {
    return objective == Objective::utility ? utility_marginal_max_ : welfare_marginal_max_;
  }

  /// max f(1..n) and min f(1..n) (0 <= n <= N): what one of n platoon members can save per
  /// metre at best and at worst, for bounds valid with any saving table.
  double best_share(int n) const { return best_share_[static_cast<std::size_t>(n)]; }
  double worst_share(int n) const { return worst_share_[static_cast<std::size_t>(n)]; }
  /// True when f(1) <= f(2) <= ... <= f(N): joining a platoon never lowers a member's
  /// saving. The exact searches use tighter bounds then.
  bool saving_nondecreasing() const { return saving_nondecreasing_; }

  /// The profile s_i = t_i.
  Profile preferred_profile() const;
  /// Throws InvalidInput unless `profile` gives every vehicle a slot of its action set.
  void check_profile(const Profile& profile) const;

 private:
  struct ActionRange {
    int first, last, preferred;
  };
  Instance instance_;
  std::vector<double> slots_;
  std::vector<ActionRange> actions_;
  std::vector<int> path_offset_;  // per node; paths stored once per destination
  std::vector<int> path_edges_;
  std::vector<double> path_edge_lengths_;
  std::vector<double> saving_;
  std::vector<double> potential_term_;
  std::vector<double> utility_marginal_;
  std::vector<double> welfare_marginal_;
  std::vector<double> best_share_;
  std::vector<double> worst_share_;
  bool saving_nondecreasing_ = true;
  double utility_marginal_max_ = 0;
  double welfare_marginal_max_ = 0;
};

}  // namespace platoon
