#pragma once
/// Exact evaluation of a profile from scratch, and the plain best response that every
/// faster solver is checked against.

#include <vector>

#include "model/game.hpp"

namespace platoon {

/// The sub-platoon on one edge: how many members of the platoon traverse it.
struct SubPlatoon {
  int edge = -1;
  int size = 0;
};

/// The vehicles that chose one slot (two or more of them).
struct Platoon {
  int slot = -1;
  std::vector<int> vehicles;      ///< file order
  std::vector<SubPlatoon> edges;  ///< every edge some member uses, in edge order
};

/// Every figure of SPEC §1 for one profile.
struct Evaluation {
  std::vector<double> utilities;     ///< u_i
  std::vector<double> fuel_savings;  ///< the fuel term of u_i
  double welfare = 0;                ///< W = F - D
  double potential = 0;              ///< Phi
  double fuel_saving = 0;            ///< F
  double deviation_cost = 0;         ///< D
  double non_platooning_share = 0;   ///< share of vehicles alone on their first edge
  std::vector<Platoon> platoons;     ///< by slot
};

/// Evaluates `profile` from scratch in O(sum of path lengths).
Evaluation evaluate(const Game& game, const Profile& profile);

/// A vehicle's best unilateral change: `gain` > kTolerance means it improves.
struct Improvement {
  int vehicle = -1;
  int slot = -1;    ///< the slot the plain best response picks
  double gain = 0;  ///< value at `slot` minus the value now
};

/// For each edge of P(i) (origin first), how many other vehicles `profile` puts at `slot`
/// on it, counted from scratch over all vehicles.
std::vector<int> others_on_path(const Game& game, const Profile& profile, int i, int slot);

/// Value of `slot` for vehicle `i` with the others fixed at `profile`, computed from
/// scratch over all vehicles: u_i for Objective::utility, the change in W relative to
/// i's absence for Objective::welfare.
double plain_value(const Game& game, const Profile& profile, int i, int slot, Objective objective);

/// The best response rule of SPEC §2 applied to plain values: i keeps its slot unless some
/// slot gains more than kTolerance; then it takes the earliest slot within kTolerance of
/// the best. O(|S_i| N |P(i)|): the reference, not the fast path.
Improvement plain_best_response(const Game& game, const Profile& profile, int i, Objective objective);

}  // namespace platoon
