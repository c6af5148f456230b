#pragma once
/// The pure NE of one sub-game counted and optimised over, not listed: a dynamic program
/// over the slots in time order whose state is the frontier (who still waits, and for every
/// member whose window is still open the one number its equilibrium condition needs).

#include <optional>

#include "model/subgames.hpp"
#include "solvers/enumeration/enumerate.hpp"
#include "solvers/solver.hpp"

namespace platoon {

/// What the program found: the exact number of NE of the sub-game, and the best and the
/// worst of them by welfare (slots per member; W and Phi of the sub-game alone).
struct FrontierEquilibria {
  ExactCount count{0};
  LocalEquilibrium best{{}, -1e308, 0};
  LocalEquilibrium worst{{}, 1e308, 0};
};

/// A vehicle's equilibrium condition only compares slots of its own window, so going
/// through the slots in time order, once the group of a slot is chosen every comparison
/// with that slot is exact (SPEC §2 tolerance). The state after a slot is the set of
/// waiting members and, for each member whose window is still open, either its utility
/// where it left (no later slot may beat it) or the best utility it passed up (the slot
/// it leaves at must reach it). States with equal data merge, adding their counts and
/// keeping the best and worst welfare. Valid for any saving table. False when a limit
/// stopped it (the watch says which); `out` is then incomplete.
bool count_equilibria(const Game& game, const Subgame& sub, StopWatch& watch, FrontierEquilibria& out);

/// The best NE of the sub-game by welfare where counting them all is out of reach: the
/// same program, branch and bound. A state whose W so far plus the Lagrangian bound on
/// what its waiting members and the later ones can add (lagrangian.hpp, for W, whatever
/// the NE conditions) falls below `known`, the W of an NE of the sub-game, is dropped: no
/// NE through it beats the known one. On the hub day's chain of 231 trucks it keeps at
/// most a few thousand states of a slot where the count has hundreds of thousands. The
/// floor starts just under the bound and is lowered until a pass finds an NE (the best:
/// every NE above that floor was kept), at most to `known`. `out` is the best NE, or empty
/// when no NE reaches `known` (up to rounding). False when a limit stopped it.
bool best_equilibrium(const Game& game, const Subgame& sub, double known, StopWatch& watch,
                      std::optional<LocalEquilibrium>& out);

}  // namespace platoon
