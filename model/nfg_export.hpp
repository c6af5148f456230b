#pragma once
/// The game in Gambit's strategic-form payoff format (.nfg).

#include <cstdint>
#include <ostream>

#include "model/game.hpp"

namespace platoon {

/// Most payoff numbers `platoon export-nfg` writes (profiles x vehicles), about 200 MB.
inline constexpr std::uint64_t kMaxNfgPayoffs = 10'000'000;

/// Profiles x vehicles, saturating at UINT64_MAX.
std::uint64_t nfg_payoff_count(const Game& game);

/// Writes `NFG 1 R` with players = vehicles (by id), strategies = their slots in time
/// order (labelled by departure time), and one outcome per profile with the first
/// player's strategy changing fastest. Throws InvalidInput when the count exceeds `limit`.
/// Payoffs are the doubles' shortest round-trip decimals, or with `rational` exact
/// rationals "a/b" of the instance's decimals (ExactPayoffs), so that ties the doubles
/// break in the last place stay ties for an exact reader.
void write_nfg(const Game& game, std::ostream& out, std::uint64_t limit = kMaxNfgPayoffs, bool rational = false);

}  // namespace platoon
