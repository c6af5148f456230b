#pragma once
/// Every pure Nash equilibrium, with the social optimum, the price of anarchy and of stability.

#include <optional>
#include <vector>

#include "model/exact_payoffs.hpp"
#include "solvers/maximiser.hpp"
#include "solvers/registry.hpp"
#include "solvers/report_format.hpp"

namespace platoon {

/// Most equilibria listed by default (option `max-listed`); beyond that they are counted
/// and summarised (best and worst by welfare), not listed.
inline constexpr std::size_t kMaxListedEquilibria = 10000;
/// Sub-games of at least this many vehicles are counted over the frontier, not listed
/// (option `frontier-from`); the listing search needs one bit per member.
inline constexpr std::int64_t kCountFrom = 65;

/// What `enumerate` reports besides its profile (Result::report). With arithmetic `exact`,
/// exact_decisions counts NE decisions (one per member of each listed sub-game NE), how
/// many needed rationals, and how many NE within the tolerance failed exactly.
class EquilibriumSummary : public SolverReport {
 public:
  std::vector<Equilibrium> equilibria;  ///< listed ones (may be capped, see count)
  /// How many pure NE there are when `complete`; otherwise a lower bound (every sub-game
  /// of a potential game has at least one).
  double count = 0;
  ExactCount exact_count;   ///< the same count, exactly (products pass 2^64 at hub scale)
  bool complete = true;     ///< every sub-game was searched to the end
  bool listed_all = true;   ///< `equilibria` holds all `count` of them
  double best_welfare = 0;  ///< of the NE found
  double worst_welfare = 0;
  Profile worst;              ///< empty when no NE was found
  double social_optimum = 0;  ///< W* (the best known when not proven)
  bool optimum_proven = true;
  /// The best NE's W is exact though the count may not be (every sub-game's best NE was
  /// proven: the search ended, or branch and bound found it first).
  bool best_proven = true;
  /// PoA exact only when complete and W* proven, PoS when the best NE and W* are proven;
  /// absent otherwise (never a partial ratio).
  std::optional<double> price_of_anarchy;
  std::optional<double> price_of_stability;
  /// Where those are absent but an NE of every sub-game is known: PoA >= W* (best known) /
  /// the worst known NE's W, PoS <= W*'s proven bound / the best known NE's W (absent when
  /// PoS is exact), each where its denominator is positive. Bounds, however the search was
  /// stopped.
  std::optional<double> price_of_anarchy_at_least;
  std::optional<double> price_of_stability_at_most;
  std::optional<ExactDecisions> exact_decisions;  ///< with arithmetic exact

  void write_json(const Game& game, nlohmann::ordered_json& solution) const override;
  std::vector<std::string> csv_cells(const Game& game) const override;
  void write_text(const Game& game, std::ostream& out) const override;
  std::vector<Profile> claimed_equilibria() const override;
  /// The columns csv_cells fills.
  static std::vector<std::string> csv_columns();
};

/// The NE of one group of vehicles (an independent sub-game): members' slots, and W and Phi
/// of the group alone.
struct LocalEquilibrium {
  std::vector<int> slots;
  double welfare;
  double potential;
};

/// What a search of one group found: its NE (listed up to a cap), how many, the best and
/// the worst by welfare.
struct LocalSet {
  std::vector<LocalEquilibrium> listed;
  double count = 0;
  /// The count exactly, when it was counted rather than listed (it may pass 2^64).
  std::optional<ExactCount> exact;
  LocalEquilibrium best{{}, -1e308, 0};
  LocalEquilibrium worst{{}, 1e308, 0};
  /// The best NE is known exactly though the search may have stopped (best_equilibrium
  /// ran to its end): the better of `best` and the known NE's restrictions is it.
  bool best_proven = false;
};

/// The whole game's NE from its independent groups' (they multiply): the count, the
/// listed products, the best and worst, W* (proven by the exact maximiser under `watch`),
/// PoA and PoS, into `summary`; `result` gets W*'s limit if one stopped it. A stopped group
/// counts at least 1 when `at_least_one` (true in a potential game). Returns the best NE,
/// or nullopt when some group has none.
/// With `known` (NE of the whole game), a stopped group's best and worst are the best and
/// worst of what its search saw and of the known NE's slots there (which stand in where
/// none was seen): the summary then has an NE of the whole game and the bounds on PoA and
/// PoS (products are listed only from searched groups). With `known_optimum`, W* is that
/// (already maximised) instead.
std::optional<Profile> join_equilibria(const Game& game, const std::vector<std::vector<int>>& groups,
                                       const std::vector<LocalSet>& sets, bool at_least_one, std::size_t max_listed,
                                       const Hooks& hooks, StopWatch& watch, Result& result,
                                       EquilibriumSummary& summary, const std::vector<Profile>& known = {},
                                       const Maximum* known_optimum = nullptr);

/// `enumerate`: splits the game into independent sub-games (their NE sets multiply) and
/// searches each over its slots in time order: at each slot a subset of the members whose
/// windows contain it leaves (those whose windows close must). Once a slot is decided its
/// platoon sizes are exact, so every stay-versus-deviate comparison between decided slots
/// is exact too, and a partial profile is abandoned at the first vehicle that would
/// certainly move (SPEC §2 tolerance). Valid for any saving table. Reports every NE found
/// through hooks.on_equilibrium, `departures` = the best NE by welfare, W* from the exact
/// maximiser, PoA = W* / min W, PoS = W* / max W (SPEC §2 for non-positive denominators).
SolverEntry enumerate_solver();

/// SPEC §2: W* / W when W > 0; 1 when W* = 0 (within tolerance); null otherwise.
std::optional<double> welfare_ratio(double optimum, double welfare);

}  // namespace platoon
