#pragma once
/// The exact maximisers' local search: the moves that turn a relaxed or a beam's profile
/// into the incumbent the exact pass is held to.

#include <vector>

#include "model/subgames.hpp"
#include "solvers/solver.hpp"

namespace platoon {

/// Local moves on `slots` (one slot per member of `sub`, as game slots) until none raises
/// the objective, or `watch` says stop. First one member at a time to the slot of its
/// window that raises the objective most; where none does, a whole group to another slot
/// all its members' windows hold (joining who is there). Dense windows make few large
/// platoons, and the best place of one is out of reach of single moves: each member alone
/// loses by leaving it (100 trucks in alpha 1,500, seed 1: two platoons of 23 and 39
/// shifted by 14 and 19 s close the 0.065 % the single moves left). `marginal[m]` is what
/// one metre is worth to a member joining m others, `platoon_term[n]` the sum of the first
/// n (the objective's edge term for a platoon of n). A move changes only two slots'
/// groups, so its gain is read off the per-slot counts (a chain of thousands stays cheap).
template <class Mask>
void improve_by_local_moves(const BasicSubgame<Mask>& sub, const std::vector<double>& marginal,
                            const std::vector<double>& platoon_term, std::vector<int>& slots, StopWatch& watch);

}  // namespace platoon
