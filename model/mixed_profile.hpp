#pragma once
/// Mixed profiles on the compact game: each vehicle plays each slot of S_i with some
/// probability, independently. Every (edge, slot) count is then a Poisson-binomial
/// variable, so expected utilities, E[W], E[Phi] and the derivatives of the expected
/// utilities are exact sums over its distribution: no sampling and no payoff table.

#include <vector>

#include "model/game.hpp"

namespace platoon {

/// Two vehicles that may meet at one slot on a shared edge: the flat indices of (i, s) and
/// (j, s), i before j in file order. Vehicle j's probability of slot s moves vehicle i's
/// expected utility of the same slot (and of no other), and by the exact potential
/// d u_i(s) / d p_j(s) = d u_j(s) / d p_i(s): one slope per pair.
struct SlotPair {
  int first;
  int second;
};

/// The expected figures of a mixed profile.
struct MixedFigures {
  double welfare = 0;         ///< E[W]
  double potential = 0;       ///< E[Phi]
  double fuel_saving = 0;     ///< E[F]
  double deviation_cost = 0;  ///< E[D]
};

/// The mixed extension of a game, or of one of its independent sub-games (a set of
/// vehicles that meet no one outside it: independent_subgames). Its players are numbered
/// 0..players()-1, player k being the game's vehicle vehicle(k). A mixed profile is one
/// flat vector: player k's probabilities of its slots first_slot(k)..last_slot(k), at
/// offset(k), players in order.
class MixedGame {
 public:
  /// The whole game: player k is vehicle k.
  explicit MixedGame(const Game& game);
  /// The sub-game of `vehicles` (ascending). Their utilities are those of the whole game
  /// only when no one outside the set shares a slot and an edge with them.
  MixedGame(const Game& game, std::vector<int> vehicles);

  const Game& game() const { return *game_; }
  int players() const { return static_cast<int>(vehicles_.size()); }
  /// The game's index of player k.
  int vehicle(int k) const { return vehicles_[static_cast<std::size_t>(k)]; }
  const std::vector<int>& vehicles() const { return vehicles_; }
  int first_slot(int k) const { return game_->first_slot(vehicle(k)); }
  int last_slot(int k) const { return game_->last_slot(vehicle(k)); }
  int action_count(int k) const { return game_->action_count(vehicle(k)); }
  /// Sum over players of |S_i|: the length of a flat mixed profile.
  int size() const { return size_; }
  int offset(int k) const { return offset_[static_cast<std::size_t>(k)]; }
  /// Flat index of (player k, slot); slot must be in S_i.
  int index(int k, int slot) const { return offset(k) + slot - first_slot(k); }
  /// Every player uniform on its slots (the logit branch at lambda = 0).
  std::vector<double> uniform() const;
  /// The players' slots of a pure profile of the whole game, as a mixed profile.
  std::vector<double> pure(const Profile& profile) const;

  /// Every pair whose slope can be nonzero, fixed by the game (the Jacobian's pattern).
  const std::vector<SlotPair>& slot_pairs() const { return pairs_; }
  /// u_i(s) against the others' mix, for every (i, s): the expected utility of vehicle i
  /// playing s for sure. With `slopes`, also d u_i(s) / d p_j(s) for each of slot_pairs().
  /// O(sum over (edge, slot) of k^2), k the vehicles that may be there, with or without
  /// slopes (up to O(k^3) where many of them play the slot with nearly equal probability).
  void expected_utilities(const std::vector<double>& p, std::vector<double>& utilities,
                          std::vector<double>* slopes = nullptr) const;
  /// E[W], E[Phi], E[F], E[D] of the mixed profile (of the players' share: over the
  /// cells they use and their deviations).
  MixedFigures expected_figures(const std::vector<double>& p) const;

  /// True when no permutation of the players and their slots but the identity keeps what
  /// the players' choices depend on (each one's payoffs up to a function of the others'
  /// play; in this exact potential game, Phi), players of one slot aside. Proven by colour
  /// refinement on Phi's main effects and pair interactions over the uniform mix, which
  /// ends with every (player, slot) of a player with a choice told apart. False where it
  /// cannot tell two apart: a symmetry may then exist (identical trucks, slots whose costs
  /// mirror each other, meetings that mirror each other's), and with it branch points of
  /// the logit correspondence, which a game without one has only by coincidence.
  bool without_symmetry() const;

 private:
  struct Cell {
    int slot;
    double length;             ///< d(e), summed over the edges whose users at the slot are `members`
    std::vector<int> members;  ///< players whose window holds the slot and whose path has the edge
    std::vector<int> flat;     ///< their flat indices at the slot (the hot loops read these)
    std::vector<int> pairs;    ///< members a < b (positions) in row order: the index into pairs_
  };
  const Game* game_;
  std::vector<int> vehicles_;
  std::vector<int> offset_;
  std::vector<double> deviation_;    ///< beta per flat index
  std::vector<double> saving_step_;  ///< f(m + 1) - f(m), m = 0..players - 1
  int size_ = 0;
  std::vector<Cell> cells_;
  std::vector<SlotPair> pairs_;
};

}  // namespace platoon
