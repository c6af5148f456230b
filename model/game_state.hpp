#pragma once
/// The incremental game state shared by all solvers: a profile with the platoon sizes
/// n(e, slot) kept up to date, so that a move costs O(|P(i)|) and a best response costs
/// about (slots shared with others in the window) x |P(i)|.

#include <cstdint>
#include <span>
#include <vector>

#include "model/evaluation.hpp"
#include "model/game.hpp"

namespace platoon {

/// n(e, slot) for every edge and slot. The busiest edges (those near the origin, which
/// every best response reads first) get a dense row over all slots, as many as a memory
/// budget allows; the others keep only their non-zero entries in an open-addressing hash,
/// so memory stays O(rows x slots + sum |P(i)|).
class PlatoonCounts {
 public:
  /// `traffic[e]` ranks the edges for dense rows; `dense_cells` caps rows x slots.
  PlatoonCounts(int slots, const std::vector<int>& traffic, std::uint64_t dense_cells);
  int get(int slot, int edge) const {
    const int row = row_[static_cast<std::size_t>(edge)];
    if (row >= 0) return dense_[static_cast<std::size_t>(row) * slots_ + static_cast<std::size_t>(slot)];
    return sparse_get(slot, edge);
  }
  /// Adds `delta` and returns the new count.
  int add(int slot, int edge, int delta);

 private:
  struct Entry {
    std::uint64_t key;  // 0: empty
    std::int32_t value;
  };
  std::uint64_t key(int slot, int edge) const {
    return static_cast<std::uint64_t>(slot) * row_.size() + static_cast<std::uint64_t>(edge) + 1;
  }
  int sparse_get(int slot, int edge) const;
  std::size_t find(std::uint64_t key) const;
  void grow();

  std::size_t slots_;
  std::vector<int> row_;  // dense row of each edge, or -1
  std::vector<std::int32_t> dense_;
  std::vector<Entry> table_;
  std::size_t used_ = 0;
  int shift_ = 0;
};

/// What a vehicle's best response (SPEC §2) is, and what it is worth.
struct BestResponse {
  int slot = -1;       ///< the slot the rule picks (the current one if nothing gains)
  double value = 0;    ///< value of `slot`
  double current = 0;  ///< value of the current slot
};

/// How GameState stores its counts: dense rows within a 64 MB budget, or forced all
/// dense or all sparse (tests cover every path).
enum class Storage { automatic, dense, sparse };

/// Not thread-safe (best_response uses scratch space): one state per thread.
class GameState {
 public:
  GameState(const Game& game, Profile start, Storage storage = Storage::automatic);

  const Game& game() const { return game_; }
  const Profile& profile() const { return profile_; }
  int slot_of(int i) const { return profile_[static_cast<std::size_t>(i)]; }
  int count(int slot, int edge) const { return counts_.get(slot, edge); }
  /// How many vehicles chose `slot`.
  int occupancy(int slot) const { return occupancy_[static_cast<std::size_t>(slot)]; }

  /// Moves vehicle i to `slot` (one of its actions): O(|P(i)|).
  void move(int i, int slot);

  /// Value of `slot` for vehicle i, the others fixed: u_i when objective is utility;
  /// for welfare, W with i at `slot` minus W without i.
  double value(int i, int slot, Objective objective) const;
  /// u_i(s) at the current profile.
  double utility(int i) const { return value(i, slot_of(i), Objective::utility); }

  /// The best response of i with the exact rule of SPEC §2 (tolerance, earliest slot
  /// among the near-best); the same choice as plain_best_response, much faster.
  BestResponse best_response(int i, Objective objective) const;

 private:
  /// What a best response reads of vehicle i, gathered once.
  struct Mover {
    int vehicle;
    int slot;                    // current slot
    std::span<const int> edges;  // P(i)
    std::span<const double> lengths;
    double length;  // sum of lengths
  };
  Mover mover(int i) const;
  double value(const Mover& m, int slot, const std::vector<double>& h) const;
  /// Whether some other vehicle takes i's first edge at `slot`.
  bool shared(int i, int slot) const;
  /// Calls fn(slot) for each slot in [lo, hi] where others take i's first edge, ascending.
  template <class Fn>
  void for_each_shared(int i, int lo, int hi, Fn&& fn) const;

  /// The phases of best_response. The nearest slots on each side of p (inclusive) where
  /// nobody else takes i's first edge, -1 where there is none.
  std::pair<int, int> nearest_unshared(int i, int p, int lo, int hi) const;
  /// Values the shared slots of [lo, hi] into scratch_, outward from p, skipping those
  /// that cannot come within tolerance of `best`; returns the best value and sets
  /// [first, end) to the evaluated entries of scratch_.
  double scan_shared(const Mover& m, int p, int lo, int hi, const std::vector<double>& h, double bound, double best,
                     std::size_t& first, std::size_t& end) const;
  /// SPEC §2's tie rule: the earliest slot within tolerance of `best`, among the evaluated
  /// shared slots and the unshared ones (worth `alone - beta`).
  BestResponse earliest_near_best(int i, double best, double alone, std::pair<int, int> unshared, std::size_t first,
                                  std::size_t end, double now) const;

  const Game& game_;
  Profile profile_;
  PlatoonCounts counts_;
  std::vector<int> occupancy_;
  // One bit per (root branch, slot): someone of that branch left at that slot. Kept only
  // when it fits in a modest array; otherwise shared() asks the counts.
  bool branch_bits_ = false;
  std::size_t words_per_branch_ = 0;
  std::vector<std::uint64_t> branch_occupied_;
  mutable std::vector<std::pair<int, double>> scratch_;
};

/// Every vehicle with an improvement on its utility: empty exactly at an NE.
std::vector<Improvement> improvements(const Game& game, const Profile& profile);

}  // namespace platoon
