#pragma once
// Helpers shared by the tests: small random games of every kind the model allows.

#include <string>
#include <vector>

#include "model/game.hpp"
#include "model/generator.hpp"
#include "model/instance.hpp"
#include "model/players.hpp"

namespace platoon::testing {

/// A small random game: a random tree, preferred times on a coarse grid (so that ties
/// repeat), random windows, a follower or a non-monotone table saving, linear or
/// asymmetric deviation. Sizes: 1..max_vehicles vehicles, 2..max_nodes nodes.
Instance random_small_instance(Rng& rng, int max_vehicles = 6, int max_nodes = 7);

/// A draw of the paper's set-up (its network, window +-500 s, paper constants).
Game paper_game(int vehicles, double alpha, std::uint64_t seed);

/// Parses an instance from JSON text (for hand-written cases).
Game game_from_json(const std::string& text);

/// The profile whose vehicle i takes the k-th slot of its action set, k = digits of
/// `code` in the mixed radix of the action counts.
Profile decode_profile(const Game& game, long long code);
/// Whether the exact maximisers were built with engine `name` (e.g. "milp", which needs
/// PLATOON_WITH_CBC).
bool has_engine(const std::string& name);

/// A file's bytes ("" when it cannot be read).
std::string slurp(const std::string& path);
/// The rows of a CSV text, each split at its commas (no cell holds one; an empty last
/// cell is kept).
std::vector<std::vector<std::string>> csv_rows(const std::string& text);

/// Number of profiles (product of action counts).
long long profile_count(const Game& game);

/// Fleet p's utility at `s`: its trucks' utilities summed, from evaluate().
double fleet_utility(const Game& game, const Players& players, int p, const Profile& s);

/// A brute-force fleet best response: every joint action of fleet p's trucks, the others
/// fixed. Returns the best value; `chosen` becomes the fleet_response.hpp rule's choice
/// (the current joint action unless the best gains more than the tolerance, else, within
/// the tolerance of the best, the one whose departures listed in time order, one slot's
/// trucks in file order, come first lexicographically).
double brute_fleet_response(const Game& game, const Players& players, int p, const Profile& s, Profile& chosen);

/// Whether no fleet of the instance (Players::by_fleet) gains more than the tolerance by
/// any joint change at `s`, by brute force.
bool fleet_equilibrium(const Game& game, const Profile& s);

}  // namespace platoon::testing
