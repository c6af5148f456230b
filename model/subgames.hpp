#pragma once
/// Independent sub-games: vehicles that can never share both a slot and an edge do not
/// affect each other's utilities, so the game splits into a product of smaller games.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "model/game.hpp"
#include "model/lane_mask.hpp"

namespace platoon {

/// Groups of vehicles (each ascending) such that two vehicles in different groups never
/// share a slot and an edge: either their windows share no slot or they leave the origin
/// by different edges. Utilities, W and Phi are sums over the groups, and a profile is an
/// NE exactly when its restriction to every group is. Groups come in order of their
/// smallest vehicle.
std::vector<std::vector<int>> independent_subgames(const Game& game);

}  // namespace platoon

namespace platoon {

/// One independent sub-game, prepared for exact search. The searches go through its slots
/// in time order and only the members whose windows hold the current slot are undecided,
/// so a mask over lanes is enough: each member owns a lane (bit) for its window's slots,
/// and a lane is reused once its member's window has closed (interval colouring). A mask
/// at slot t means the members on those lanes at t. With at most 64 members the lanes are
/// the members themselves (lane k = member k), which is what `users` and `all` assume.
/// `Mask` is a set of lanes (lane_mask.hpp): one word for the searches capped at 64 lanes,
/// more for the maximisers' program.
template <class Mask>
struct BasicSubgame {
  std::vector<int> vehicles;                 ///< global indices of the members, ascending
  int first_slot = 0;                        ///< earliest slot any member may take
  int last_slot = -1;                        ///< latest
  int edge_count = 0;                        ///< edges some member uses
  int width = 0;                             ///< lanes in use: the most windows holding one slot
  std::vector<int> lane;                     ///< per member
  std::vector<std::vector<int>> paths;       ///< per member, local edge ids, origin first
  std::vector<std::vector<double>> lengths;  ///< d(e) along each path
  std::vector<Mask> starts;                  ///< per slot from first_slot: lanes whose window opens there
  std::vector<Mask> ends;                    ///< lanes whose window closes there
  std::vector<Mask> in_window;               ///< per slot from first_slot: lanes whose window holds it
  Mask all{};                                ///< every lane
  std::vector<Mask> users;                   ///< per local edge: members that use it (lanes are members only)

  int size() const { return static_cast<int>(vehicles.size()); }
  int slot_span() const { return last_slot - first_slot + 1; }
  /// The member on `lane` at slot index t (the lane must be in in_window[t]).
  int member_at(int t, int lane) const {
    return lane_member[static_cast<std::size_t>(t) * static_cast<std::size_t>(width) + static_cast<std::size_t>(lane)];
  }
  /// Lanes at slot index t whose members use local edge e.
  Mask users_at(int t, int e) const { return slot_users[slot_edge(t, e)]; }
  /// Members whose windows open after slot index t and use local edge e: they are not on
  /// any lane yet, so the bounds count them.
  int later_users(int t, int e) const { return later_user_counts[slot_edge(t, e)]; }
  /// Sum over the members whose windows open after slot index t of their least deviation.
  double later_cost(int t) const { return later_costs[static_cast<std::size_t>(t)]; }
  /// Members whose window opens after slot index t (their first slots are ascending
  /// along `by_start`): by_start[later_from(t)..] are they.
  int later_from(int t) const { return later_begin[static_cast<std::size_t>(t)]; }
  /// Members in slot index t's window, by lane.
  std::span<const int> present(int t) const {
    return {present_members.data() + present_offset[static_cast<std::size_t>(t)],
            present_members.data() + present_offset[static_cast<std::size_t>(t) + 1]};
  }

  /// beta of member k at slot index t (from first_slot), t inside k's window; the searches
  /// read it in their inner loops, so it is tabulated once.
  double deviation(int k, int t) const {
    const std::ptrdiff_t at = static_cast<std::ptrdiff_t>(deviation_offset[static_cast<std::size_t>(k)]) + t;
    return deviations[static_cast<std::size_t>(at)];
  }

  /// min beta of member k over the slots of its window at slot index t or later
  /// (0 <= t <= slot_span()); 1e308 past its window. Both searches bound with it.
  double least_cost(int k, int t) const {
    const std::size_t m = static_cast<std::size_t>(k);
    const int row = window_last[m] - window_first[m] + 1;  // the row's last entry is 1e308
    return least_costs[least_cost_offset[m] + static_cast<std::size_t>(std::clamp(t - window_first[m], 0, row))];
  }
  int window_start(int k) const { return window_first[static_cast<std::size_t>(k)]; }
  int window_end(int k) const { return window_last[static_cast<std::size_t>(k)]; }

  bool recycled = false;
  std::vector<int> by_start;          ///< members by first slot (ties by index)
  std::vector<double> deviations;     ///< per member, its window's slots in order
  std::vector<int> deviation_offset;  ///< where member k's row would hold slot index 0
  std::vector<double> least_costs;    ///< per member, one entry per slot of its window and 1e308
  std::vector<std::size_t> least_cost_offset;
  std::vector<int> window_first, window_last;  ///< per member, slot indices
  std::vector<double> edge_lengths;            ///< d(e) per local edge
  std::vector<int> lane_member;                ///< slot_span() x width
  std::vector<Mask> slot_users;                ///< slot_span() x edge_count
  std::vector<int> later_user_counts;          ///< slot_span() x edge_count
  std::vector<double> later_costs;             ///< per slot index
  std::vector<int> later_begin;                ///< per slot index
  std::vector<int> present_offset, present_members;

 private:
  std::size_t slot_edge(int t, int e) const {
    return static_cast<std::size_t>(t) * static_cast<std::size_t>(edge_count) + static_cast<std::size_t>(e);
  }
};

/// The sub-game of the searches with one-word masks.
using Subgame = BasicSubgame<std::uint64_t>;

/// Most lanes the equilibrium searches' masks hold: the widest frontier (windows holding
/// one slot) they take. Chains of any length pass; only this width is capped.
inline constexpr int kMaxFrontier = 64;
/// The same for the maximisers' program, whose masks have up to four words.
inline constexpr int kMaxProgramFrontier = 256;
/// Largest sub-game whose lanes can be its members (one bit per member).
inline constexpr int kMaxSubgameVehicles = 64;

/// A member's window as global slots, first to last.
struct SlotRange {
  int first, last;
};
/// The members' action sets S_i.
std::vector<SlotRange> action_ranges(const Game& game, const std::vector<int>& members);
/// Every vehicle's S_i, by vehicle.
std::vector<SlotRange> action_ranges(const Game& game);

/// windows[i] for the members i, in member order.
std::vector<SlotRange> windows_of(const std::vector<SlotRange>& windows, const std::vector<int>& members);

/// independent_subgames with every vehicle i's window narrowed to windows[i] (inside S_i).
std::vector<std::vector<int>> independent_subgames(const Game& game, const std::vector<SlotRange>& windows);

/// Per vehicle, the part of S_i where an NE (objective utility) or a maximiser of W
/// (welfare) may put it; Phi's maximisers are NE. At slot s a vehicle brings its
/// objective at most U(s): per edge of its path the largest marginal h(n) d(e) over the n
/// that the vehicles whose windows hold s allow, less beta_i(s); at any slot t at least
/// L(t), the same with the least h. Where U(s) is below max_t L(t) by more than the
/// tolerance, a move to that t gains more than the tolerance, so s is ruled out (with the
/// rounding's margin); ruled-out slots lower the others' counts, so this is repeated until
/// nothing changes. Each range is the hull of what is left: it always holds the slot of
/// max L (for the paper's savings the preferred slot). Slots outside need no check either:
/// moving there never gains.
std::vector<SlotRange> admissible_windows(const Game& game, Objective objective);

/// The frontier's width of `members` (the most windows that hold one slot) and the first
/// slot where it is reached.
struct FrontierWidth {
  int width = 0;
  int slot = 0;
};
FrontierWidth frontier_width(const Game& game, const std::vector<int>& members);
FrontierWidth frontier_width(const std::vector<SlotRange>& windows);

/// The one message for a sub-game whose frontier is wider than a search's `cap`.
std::string frontier_message(const Game& game, std::size_t members, const FrontierWidth& width, int cap = kMaxFrontier);
/// The one message for a sub-game above kMaxSubgameVehicles (searches that need a lane per member).
std::string subgame_size_message(std::size_t members);

/// Prepares `members` (ascending) for exact search. Lanes are the members when there are
/// at most kMaxSubgameVehicles of them and `recycle` is false; otherwise lanes are reused
/// as windows close, and the frontier must be at most kMaxFrontier wide.
Subgame make_subgame(const Game& game, const std::vector<int>& members, bool recycle = false);
/// The same with member k's window narrowed to windows[k] (inside S_i): the search over a
/// neighbourhood of a profile, where the members held fixed get their own slot alone.
Subgame make_subgame(const Game& game, const std::vector<int>& members, bool recycle,
                     const std::vector<SlotRange>& windows);
/// Either of the above with masks of type Mask (the frontier must fit its lanes).
template <class Mask>
BasicSubgame<Mask> make_subgame_of(const Game& game, const std::vector<int>& members, bool recycle,
                                   const std::vector<SlotRange>& windows);

}  // namespace platoon
