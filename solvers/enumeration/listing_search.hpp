#pragma once
/// The listing search of one independent sub-game, `enumerate`'s core: every pure NE, slot
/// by slot (solvers/enumeration/enumerate.hpp says how it is used).

#include <cstddef>

#include "model/subgames.hpp"
#include "solvers/enumeration/enumerate.hpp"

namespace platoon {

/// How a listing ended.
enum class Listing {
  finished,    ///< every NE of the sub-game is in the set (listed up to max-listed, all counted)
  stopped,     ///< a limit stopped it (the watch says which); the set has what it saw
  overflowed,  ///< it gave up at the first NE past a full list (count_past_list false)
};

/// Searches `sub` over its slots in time order: at each slot a subset of the members whose
/// windows contain it leaves (those whose windows close must), and a partial profile is
/// abandoned at the first vehicle that would certainly move (SPEC §2 tolerance). Into
/// `out`: the count, the best and worst NE by W, and the first `max_listed` NE of a search
/// in file order (what it held before counts as found before: a proven best stays on
/// ties). With `count_past_list` it counts past a full list; otherwise it gives up there.
Listing list_equilibria(const Game& game, const Subgame& sub, StopWatch& watch, std::size_t max_listed,
                        bool count_past_list, LocalSet& out);

}  // namespace platoon
