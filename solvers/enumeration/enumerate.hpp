#pragma once
/// Every pure Nash equilibrium, with the social optimum, the price of anarchy and of stability.

#include "solvers/solver.hpp"

namespace platoon {

/// Most equilibria listed in a Result; beyond that they are counted and summarised (best
/// and worst by welfare), not listed.
inline constexpr std::size_t kMaxListedEquilibria = 10000;

/// `enumerate`: splits the game into independent sub-games (their NE sets multiply) and
/// searches each over its slots in time order: at each slot a subset of the members whose
/// windows contain it leaves (those whose windows close must). Once a slot is decided its
/// platoon sizes are exact, so every stay-versus-deviate comparison between decided slots
/// is exact too, and a partial profile is abandoned at the first vehicle that would
/// certainly move (SPEC §2 tolerance). Valid for any saving table. Reports every NE found
/// through hooks.on_equilibrium, `departures` = the best NE by welfare, W* from the exact
/// maximiser, PoA = W* / min W, PoS = W* / max W (SPEC §2 for non-positive denominators).
Result solve_enumerate(const Game& game, const Options& options, const Hooks& hooks = {});

/// SPEC §2: W* / W when W > 0; 1 when W* = 0 (within tolerance); null otherwise.
std::optional<double> welfare_ratio(double optimum, double welfare);

}  // namespace platoon
