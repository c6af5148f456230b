#include "solvers/enumeration/enumerate.hpp"

#include <algorithm>
#include <bit>
#include <climits>
#include <cmath>

#include "model/evaluation.hpp"
#include "model/exact_payoffs.hpp"
#include "model/subgames.hpp"
#include "solvers/best_response/best_response.hpp"
#include "solvers/enumeration/equilibrium_frontier.hpp"
#include "solvers/enumeration/listing_search.hpp"
#include "solvers/exact/exact.hpp"
#include "solvers/report_format.hpp"

namespace platoon {
namespace {

/// The sub-game's exact count and its best and worst NE by the frontier program (its
/// width already checked), into `set`; what `set` lists already stays (the listing search
/// gave up after max_listed NE), otherwise the best NE stands for the sub-game in listed
/// products. False when a limit stopped it.
bool count_over_frontier(const Game& game, const std::vector<int>& group, const std::vector<SlotRange>& windows,
                         StopWatch& watch, std::size_t max_listed, LocalSet& set) {
  const Subgame sub = make_subgame(game, group, true, windows);
  FrontierEquilibria counted;
  if (!count_equilibria(game, sub, watch, counted)) return false;
  set.count = counted.count.approximate();
  set.exact = counted.count;
  if (!counted.count.is_zero()) {
    set.best = counted.best;
    set.worst = counted.worst;
    if (max_listed > 0 && set.listed.empty()) set.listed.push_back(counted.best);
  }
  return true;
}

/// A listed sub-game whose frontier is at most this wide and which has more than
/// max-listed NE is counted over the frontier once the list is full (widths measured:
/// 8-12 on the hub day's sub-games, 14-17 on N = 20 in alpha 1500).
constexpr int kHandOverWidth = 12;

/// W of the members of `group` alone in an evaluated profile: an independent sub-game's
/// share of W (their utilities depend on no one else).
double group_welfare(const Evaluation& ev, const std::vector<int>& group) {
  double welfare = 0;
  for (int v : group) welfare += ev.utilities[static_cast<std::size_t>(v)];
  return welfare;
}

/// The share of the time left that branch and bound may take; the count gets the rest (and
/// whatever branch and bound leaves). On the hub day (seed 1) it takes 6 s, the count's
/// lower bound comes from the narrow sub-games in under a second, and no time limit lets
/// the count finish the long chains.
constexpr double kBestShare = 0.75;

/// Under a time limit, the most of the time left one sub-game may take in the first round
/// of in_rounds.
constexpr double kRoundShare = 0.25;

/// How a search of one sub-game under a stop watch ended.
enum class Searched { finished, stopped, fatal };

/// Runs `search(g, w)` on the sub-games of `order` under the stop watch `w`, which may
/// stop it (`stopped`); `fatal` ends every search at once. Without a time limit each runs
/// under `watch` until the first is stopped. With one, a first round gives each at most
/// kRoundShare of the time left under its own watch, so that a sub-game that cannot finish
/// does not keep the ones after it from being searched (the hub day, seed 3: the count
/// stopped in its first wide chain with a lower bound of 1); those it stopped are searched
/// again, in the same order, with all the time left. When a limit other than a first
/// round's own time stops a search, `stopped` is marked with it and the rest are not
/// searched; a `fatal` search marks it itself.
template <class Search>
void in_rounds(const std::vector<std::size_t>& order, StopWatch& watch, const std::atomic<bool>* cancel,
               Result& stopped, Search search) {
  const auto stop = [&](const StopWatch& why) { mark_stopped(stopped, why); };
  // Without a time limit there is no first round: every sub-game goes to the last loop.
  const bool timed = watch.limits().time_seconds > 0;
  std::vector<std::size_t> again = timed ? std::vector<std::size_t>{} : order;
  for (std::size_t at = 0; timed && at < order.size(); ++at) {
    const std::size_t g = order[at];
    const double left = std::max(watch.limits().time_seconds - watch.seconds(), 1e-3);
    const std::int64_t nodes_left =
        watch.limits().nodes > 0 ? std::max<std::int64_t>(1, watch.limits().nodes - watch.nodes()) : 0;
    StopWatch own(Limits{kRoundShare * left, nodes_left, watch.limits().memory_bytes}, cancel);
    const Searched how = search(g, own);
    watch.add_nodes(own.nodes());
    if (how == Searched::fatal) return;
    if (how == Searched::finished) continue;
    if (watch.should_stop()) return stop(watch);
    if (own.reason() != StopReason::time_limit) return stop(own);
    again.push_back(g);
  }
  for (const std::size_t g : again) {
    const Searched how = search(g, watch);
    if (how == Searched::stopped) stop(watch);
    if (how != Searched::finished) return;
  }
}

/// The best NE of every sub-game whose frontier the count takes, narrow first, by branch
/// and bound from the best of the `known` NE's restrictions (best_equilibrium), into
/// sets[g] with best_proven, within kBestShare of the time left. Not in rounds
/// (in_rounds): on the hub day, seed 1, the 493-truck chain needs 5.7 s of the 7.5 s, and
/// a first round's quarter of it only spends what it then lacks.
void prove_best_equilibria(const Game& game, const std::vector<std::vector<int>>& groups,
                           const std::vector<std::vector<SlotRange>>& group_windows,
                           const std::vector<FrontierWidth>& widths, const std::vector<std::size_t>& order,
                           const std::vector<Evaluation>& known, StopWatch& watch, const std::atomic<bool>* cancel,
                           std::vector<LocalSet>& sets) {
  const double left = watch.limits().time_seconds - watch.seconds();
  if (left <= 0) return;
  StopWatch share(Limits{kBestShare * left, 0, watch.limits().memory_bytes}, cancel);
  for (const std::size_t g : order) {
    if (widths[g].width > kMaxFrontier) continue;
    double floor = -1e308;
    for (const Evaluation& ev : known) floor = std::max(floor, group_welfare(ev, groups[g]));
    const Subgame sub = make_subgame(game, groups[g], true, group_windows[g]);
    std::optional<LocalEquilibrium> best;
    if (!best_equilibrium(game, sub, floor, share, best)) break;
    if (best) sets[g].best = std::move(*best);
    sets[g].best_proven = true;
  }
  watch.add_nodes(share.nodes());
}

/// Every sub-game searched as far as the limits allow (in rounds under a time limit,
/// in_rounds); `result` says whether one was cut. A listed sub-game with more than
/// max_listed NE is counted over the frontier instead when its frontier is narrow
/// (kHandOverWidth). Vehicle i searches windows[i] only. With `known` NE every sub-game's
/// best NE is proven first (prove_best_equilibria).
std::vector<LocalSet> search_subgames(const Game& game, const std::vector<std::vector<int>>& groups,
                                      const std::vector<SlotRange>& windows, StopWatch& watch, std::size_t max_listed,
                                      std::int64_t count_from, const std::vector<Evaluation>& known,
                                      const std::atomic<bool>* cancel, Result& result) {
  std::vector<LocalSet> sets(groups.size());
  // Narrow sub-games first: when a limit stops the search it stops in the hardest, and
  // every one searched before it multiplies the count's lower bound.
  std::vector<FrontierWidth> widths(groups.size());
  std::vector<std::vector<SlotRange>> group_windows(groups.size());
  std::vector<std::size_t> order(groups.size());
  for (std::size_t g = 0; g < groups.size(); ++g) {
    group_windows[g] = windows_of(windows, groups[g]);
    widths[g] = frontier_width(group_windows[g]);
    order[g] = g;
  }
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return std::pair(widths[a].width, groups[a].size()) < std::pair(widths[b].width, groups[b].size());
  });
  if (!known.empty()) prove_best_equilibria(game, groups, group_windows, widths, order, known, watch, cancel, sets);
  // A stopped search's best is only what it saw: the proven one stays. A search that
  // starts again (the second round) starts from what was proven.
  const std::vector<LocalSet> proven = sets;
  const auto keep_proven = [&](std::size_t g) {
    if (sets[g].best_proven && proven[g].best.welfare > sets[g].best.welfare) sets[g].best = proven[g].best;
  };
  const auto search = [&](std::size_t g, StopWatch& w) {
    LocalSet set = proven[g];
    bool done = false;
    if (static_cast<std::int64_t>(groups[g].size()) >= count_from ||
        static_cast<int>(groups[g].size()) > kMaxSubgameVehicles) {
      if (widths[g].width > kMaxFrontier) {
        result.stop = StopReason::size_cap;
        result.message = frontier_message(game, groups[g].size(), widths[g]);
        return Searched::fatal;
      }
      done = count_over_frontier(game, groups[g], group_windows[g], w, max_listed, set);
    } else {
      const Subgame sub = make_subgame(game, groups[g], false, group_windows[g]);
      // Past the list a narrow frontier counts far faster than the listing, leaf by leaf
      // (the hub day's 400 trucks: 1.2 s against 64 s); a wide one can be far slower
      // (N = 20 in alpha 1500, seed 6, width 17: 20 s against 1 s).
      const bool hand_over = widths[g].width <= kHandOverWidth;
      const Listing listing = list_equilibria(game, sub, w, max_listed, /*count_past_list=*/!hand_over, set);
      done =
          listing == Listing::finished || (listing == Listing::overflowed &&
                                           count_over_frontier(game, groups[g], group_windows[g], w, max_listed, set));
    }
    // A stopped search saw part of the sub-game: of two tries the one that saw more stays
    // (the second round may have less time than the first had), with the best and the
    // worst NE either saw.
    if (!done && set.count < sets[g].count) {
      if (set.best.welfare > sets[g].best.welfare) sets[g].best = std::move(set.best);
      if (set.worst.welfare < sets[g].worst.welfare) sets[g].worst = std::move(set.worst);
    } else {
      sets[g] = std::move(set);
    }
    keep_proven(g);
    return done ? Searched::finished : Searched::stopped;
  };
  in_rounds(order, watch, cancel, result, search);
  return sets;
}

/// For each edge of member k's path (origin first), how many other members `slots` puts
/// at `slot` on it.
std::vector<int> others_on_path(const Game& game, const std::vector<int>& members, const std::vector<int>& slots,
                                std::size_t k, int slot) {
  std::vector<int> others;
  for (int e : game.path(members[k])) {
    int count = 0;
    for (std::size_t j = 0; j < members.size(); ++j) {
      if (j != k && slots[j] == slot && game.network().on_path(e, game.vehicle(members[j]).destination)) ++count;
    }
    others.push_back(count);
  }
  return others;
}

/// A member's value of `slot` with the other members where `slots` puts them: the sum
/// over its path of f(others there + 1) d(e), less its deviation cost, in doubles by the
/// sum every solver uses.
double member_value(const Game& game, const std::vector<int>& members, const std::vector<int>& slots, std::size_t k,
                    int slot) {
  const int i = members[k];
  const std::vector<double>& f = game.marginals(Objective::utility);
  const std::vector<int> others = others_on_path(game, members, slots, k, slot);
  const auto path = game.path(i);
  double value = 0;
  for (std::size_t e = 0; e < path.size(); ++e)
    value += f[static_cast<std::size_t>(others[e])] * game.edge_length(path[e]);
  return value - game.deviation(i, slot);
}

/// The same in rationals of the file's decimals.
Rational exact_member_value(const Game& game, const ExactPayoffs& exact, const std::vector<int>& members,
                            const std::vector<int>& slots, std::size_t k, int slot) {
  const int i = members[k];
  const std::vector<int> others = others_on_path(game, members, slots, k, slot);
  const auto path = game.path(i);
  Rational value = -exact.deviation(i, slot);
  for (std::size_t e = 0; e < path.size(); ++e) value += exact.saving(path[e], others[e] + 1);
  return value;
}

/// Whether no member gains anything, exactly, by a move. Doubles decide where a move
/// loses more than the tolerance (their rounding is far smaller); rationals decide the
/// rest, counted in `decisions.fallbacks`.
bool exact_equilibrium(const Game& game, const ExactPayoffs& exact, const std::vector<int>& members,
                       const std::vector<int>& slots, ExactDecisions& decisions) {
  for (std::size_t k = 0; k < members.size(); ++k) {
    const int i = members[k];
    const double now = member_value(game, members, slots, k, slots[k]);
    ++decisions.decisions;
    bool fell_back = false;
    for (int t = game.first_slot(i); t <= game.last_slot(i); ++t) {
      if (t == slots[k] || member_value(game, members, slots, k, t) - now <= -kTolerance) continue;
      if (!fell_back) ++decisions.fallbacks;
      fell_back = true;
      if (exact_member_value(game, exact, members, slots, k, t) >
          exact_member_value(game, exact, members, slots, k, slots[k])) {
        return false;
      }
    }
  }
  return true;
}

/// Arithmetic `exact`: every listed NE of every sub-game checked again in rationals, and
/// those a move improves exactly dropped (they were NE only within the tolerance). Exact
/// NE are always among the listed ones: their gains are at most the doubles' rounding.
/// Needs every NE listed; otherwise stops with size-cap and says why.
void keep_exact_equilibria(const Game& game, const std::vector<std::vector<int>>& groups, std::vector<LocalSet>& sets,
                           Result& result, ExactDecisions& decisions) {
  const ExactPayoffs exact(game);
  for (std::size_t g = 0; g < groups.size() && result.stop == StopReason::none; ++g) {
    LocalSet& set = sets[g];
    if (set.exact || static_cast<double>(set.listed.size()) != set.count) {
      result.stop = StopReason::size_cap;
      result.message = "arithmetic exact checks every NE of a sub-game, but the sub-game of " +
                       std::to_string(groups[g].size()) + " vehicles has " +
                       (set.exact ? set.exact->text() + " (counted over the frontier)" : format_number(set.count)) +
                       ", of which " + std::to_string(set.listed.size()) + " are listed (raise max-listed)";
      return;
    }
    std::vector<LocalEquilibrium> kept;
    for (LocalEquilibrium& e : set.listed) {
      if (exact_equilibrium(game, exact, groups[g], e.slots, decisions)) {
        kept.push_back(std::move(e));
      } else {
        ++decisions.dropped;
      }
    }
    set.listed = std::move(kept);
    set.count = static_cast<double>(set.listed.size());
    set.best = LocalEquilibrium{{}, -1e308, 0};
    set.worst = LocalEquilibrium{{}, 1e308, 0};
    for (const LocalEquilibrium& e : set.listed) {
      if (e.welfare > set.best.welfare) set.best = e;
      if (e.welfare < set.worst.welfare) set.worst = e;
    }
  }
}

/// The product of the sub-games' lists, when it is small enough to list.
void list_products(const Game& game, const std::vector<std::vector<int>>& groups, const std::vector<LocalSet>& sets,
                   std::size_t max_listed, const Hooks& hooks, EquilibriumSummary& summary) {
  std::vector<std::size_t> pick(groups.size(), 0);
  for (;;) {
    Equilibrium e;
    e.profile = game.preferred_profile();
    for (std::size_t g = 0; g < groups.size(); ++g) {
      const LocalEquilibrium& local = sets[g].listed[pick[g]];
      for (std::size_t k = 0; k < groups[g].size(); ++k)
        e.profile[static_cast<std::size_t>(groups[g][k])] = local.slots[k];
      e.welfare += local.welfare;
      e.potential += local.potential;
    }
    if (hooks.on_equilibrium) hooks.on_equilibrium(e);
    summary.equilibria.push_back(std::move(e));
    if (summary.equilibria.size() >= max_listed) return;
    std::size_t g = 0;
    while (g < groups.size() && ++pick[g] == sets[g].listed.size()) pick[g++] = 0;
    if (g == groups.size()) return;
  }
}

/// The W* program's settings. A frontier the NE searches refuse is refused by the program
/// too, at once (on a day of thousands the wide program runs for minutes), unless a time
/// limit bounds the wait: then the program, up to its own cap, has the time, and its W* and
/// bound tighten the bounds on PoA and PoS (10,000 trucks in a day, 60 s: PoS <= 1.042 and
/// PoA >= 1.038 against 1.249 and 1 from the cooperative sweep and the plain bound). With
/// `exact`, W* is exact too: PoA and PoS of exact NE.
DpSettings optimum_settings(bool time_limited, bool exact) {
  DpSettings settings;
  settings.lanes_at_most = time_limited ? kMaxProgramFrontier : kMaxFrontier;
  settings.exact_arithmetic = exact;
  return settings;
}

Result solve_enumerate(const Game& game, const Options& options, const Hooks& hooks) {
  StopWatch watch(options.limits, hooks.cancel);
  const std::size_t max_listed = static_cast<std::size_t>(options.values.get_integer("max-listed"));
  Result result;
  // No NE puts a vehicle where a move certainly gains more than the tolerance: those slots
  // are left out of the search (and a move to one never needs checking).
  const std::vector<SlotRange> windows = admissible_windows(game, Objective::utility);
  const std::vector<std::vector<int>> groups = independent_subgames(game, windows);
  // Under a time limit W* comes first: a count stopped by the limit would leave W* no time
  // (the hub day, 60 s: W* unproven, PoS <= 1.85), and W* is what every bound on PoA and
  // PoS divides. Its profile also starts the dynamics that stand in for stopped groups.
  const bool exact = options.values.get_string("arithmetic") == "exact";
  std::optional<Maximum> optimum;
  if (watch.limits().time_seconds > 0)
    optimum = maximise(game, ExactObjective::welfare, watch, nullptr, optimum_settings(true, exact));
  // NE of best response stand in where a search stops: from s = t, and from W*'s profile
  // when it is known (the best NE is usually near it). Under a time limit they come first:
  // they are the floor from which every sub-game's best NE is proven before the count,
  // so that PoS is exact even where the count stops (arithmetic exact needs every NE
  // listed: not there).
  StopWatch unlimited(Limits{0, 0, 0}, nullptr);
  std::vector<Profile> known;
  const auto add_stand_ins = [&] {
    if (!known.empty()) return;
    known.push_back(sweep_dynamics(game, Objective::utility, unlimited).profile);
    if (optimum) known.push_back(sweep_dynamics(game, Objective::utility, unlimited, &optimum->profile).profile);
  };
  std::vector<Evaluation> floors;
  if (watch.limits().time_seconds > 0 && !exact) {
    add_stand_ins();
    for (const Profile& p : known) floors.push_back(evaluate(game, p));
  }
  std::vector<LocalSet> sets =
      search_subgames(game, groups, windows, watch, max_listed, options.values.get_integer("frontier-from"), floors,
                      hooks.cancel, result);
  // A limit that stopped W* left the count nothing: say so, and where W* stopped.
  if (optimum && !optimum->proven && optimum->stop != StopReason::size_cap && result.stop == optimum->stop)
    result.message = optimum->message + "; W* comes first under a time limit, and the count had no time left";
  auto summary = std::make_shared<EquilibriumSummary>();
  if (exact && result.stop == StopReason::none) {
    summary->exact_decisions = ExactDecisions{};
    keep_exact_equilibria(game, groups, sets, result, *summary->exact_decisions);
  }
  // A sub-game of a potential game has at least one NE: a stopped search still counts 1,
  // and the stand-ins stand in for the groups it found none of; where the search stopped
  // also best response from every vehicle at its earliest and at its latest slot (spread
  // apart, best response ends in smaller platoons: on the hub day, seed 1, PoA >= 1.119
  // against 1.067 from the two others; a beam of 300 states per slot through the frontier
  // count, tried, gave 1.118 in 11 s, and with 100 states it lost every path).
  if (result.stop != StopReason::none ||
      std::any_of(sets.begin(), sets.end(), [](const LocalSet& set) { return set.count == 0; })) {
    add_stand_ins();
    if (result.stop != StopReason::none) {
      Profile earliest(static_cast<std::size_t>(game.vehicle_count()));
      Profile latest = earliest;
      for (int i = 0; i < game.vehicle_count(); ++i) {
        earliest[static_cast<std::size_t>(i)] = game.first_slot(i);
        latest[static_cast<std::size_t>(i)] = game.last_slot(i);
      }
      known.push_back(sweep_dynamics(game, Objective::utility, unlimited, &earliest).profile);
      known.push_back(sweep_dynamics(game, Objective::utility, unlimited, &latest).profile);
    }
  }
  const std::optional<Profile> best = join_equilibria(game, groups, sets, true, max_listed, hooks, watch, result,
                                                      *summary, known, optimum ? &*optimum : nullptr);
  result.profile = best ? *best : known.front();
  // A stopped maximiser's "best known" W* is at least the NE being returned.
  if (!summary->optimum_proven)
    summary->social_optimum = std::max(summary->social_optimum, evaluate(game, result.profile).welfare);
  result.status = result.stop == StopReason::none ? Status::optimal : Status::limit_reached;
  result.report = std::move(summary);
  result.stats.nodes = watch.nodes();
  result.stats.seconds = watch.seconds();
  return result;
}

}  // namespace

std::optional<Profile> join_equilibria(const Game& game, const std::vector<std::vector<int>>& groups,
                                       const std::vector<LocalSet>& sets, bool at_least_one, std::size_t max_listed,
                                       const Hooks& hooks, StopWatch& watch, Result& result,
                                       EquilibriumSummary& summary, const std::vector<Profile>& known,
                                       const Maximum* known_optimum) {
  summary.complete = result.stop == StopReason::none;
  summary.best_proven =
      std::all_of(sets.begin(), sets.end(), [&](const LocalSet& set) { return summary.complete || set.best_proven; });
  summary.count = 1;
  bool any_missing = false, stood_in = false;
  // The known NE count only where the search was stopped.
  std::vector<Evaluation> known_evaluations;
  if (!summary.complete) {
    for (const Profile& p : known) known_evaluations.push_back(evaluate(game, p));
  }
  Profile best = game.preferred_profile();
  Profile worst = best;
  for (std::size_t g = 0; g < groups.size(); ++g) {
    const LocalSet& set = sets[g];
    const double factor = summary.complete || !at_least_one ? set.count : std::max(1.0, set.count);
    summary.count *= factor;
    if (set.exact && !(set.exact->is_zero() && !summary.complete && at_least_one)) {
      // Counted sub-games can pass 2^64: never through a double.
      summary.exact_count.multiply(*set.exact);
    } else {
      summary.exact_count.multiply(static_cast<std::uint64_t>(factor));
    }
    if (set.count == 0 && known_evaluations.empty()) {
      any_missing = true;
      continue;
    }
    stood_in = stood_in || set.count == 0;
    // A stopped search's best and worst are only those it saw: a known NE's restriction
    // (an NE of the group) may be better or worse, and stands in where none was seen.
    const Profile* best_from = nullptr;
    const Profile* worst_from = nullptr;
    double best_welfare = set.count == 0 && !set.best_proven ? -1e308 : set.best.welfare;
    double worst_welfare = set.count == 0 ? 1e308 : set.worst.welfare;
    for (std::size_t j = 0; j < known_evaluations.size(); ++j) {
      const double welfare = group_welfare(known_evaluations[j], groups[g]);
      if (welfare > best_welfare || (best_from == nullptr && set.best.slots.empty())) {
        best_welfare = welfare;
        best_from = &known[j];
      }
      if (welfare < worst_welfare || (set.count == 0 && worst_from == nullptr)) {
        worst_welfare = welfare;
        worst_from = &known[j];
      }
    }
    for (std::size_t k = 0; k < groups[g].size(); ++k) {
      const auto v = static_cast<std::size_t>(groups[g][k]);
      best[v] = best_from != nullptr ? (*best_from)[v] : set.best.slots[k];
      worst[v] = worst_from != nullptr ? (*worst_from)[v] : set.worst.slots[k];
    }
  }
  // Products of listed sub-game NE are NE: list the first max_listed of them.
  if (!any_missing && !stood_in && max_listed > 0) list_products(game, groups, sets, max_listed, hooks, summary);
  summary.listed_all = summary.complete && summary.count == static_cast<double>(summary.equilibria.size());

  // Unless given, W* now, with the best NE as its incumbent (the best NE is within PoS of
  // W*: a far better one than the cooperative sweep).
  const Maximum optimum =
      known_optimum != nullptr
          ? *known_optimum
          : maximise(game, ExactObjective::welfare, watch, any_missing ? nullptr : &best,
                     optimum_settings(watch.limits().time_seconds > 0, summary.exact_decisions.has_value()));
  summary.social_optimum = optimum.value;
  summary.optimum_proven = optimum.proven;
  if (result.stop == StopReason::none && !optimum.proven) {
    result.stop = optimum.stop;
    result.message = optimum.message;
  }
  if (any_missing) return std::nullopt;
  // Figures of whole profiles are recomputed from scratch, as every reported figure is.
  summary.best_welfare = evaluate(game, best).welfare;
  summary.worst_welfare = evaluate(game, worst).welfare;
  summary.worst = worst;
  // The maximiser sums W in its own order: where the best NE is a social optimum its W
  // from scratch may lie an ulp above the proven W* (PoS 0.9999999999999998). W* is at
  // least the W of every profile.
  if (optimum.proven) summary.social_optimum = std::max(summary.social_optimum, summary.best_welfare);
  if (summary.complete && optimum.proven) {
    summary.price_of_anarchy = welfare_ratio(summary.social_optimum, summary.worst_welfare);
    summary.price_of_stability = welfare_ratio(summary.social_optimum, summary.best_welfare);
  } else {
    // The worst NE's W is at most the worst known's, the best NE's at least the best known's.
    // W* is at least the best known NE's W, whatever the maximiser had time for.
    const double optimum_at_least = std::max(optimum.value, summary.best_welfare);
    if (summary.worst_welfare > 0) summary.price_of_anarchy_at_least = optimum_at_least / summary.worst_welfare;
    if (summary.best_proven && optimum.proven) {
      summary.price_of_stability = welfare_ratio(summary.social_optimum, summary.best_welfare);
    } else if (summary.best_welfare > 0) {
      summary.price_of_stability_at_most = std::max(optimum.bound, summary.best_welfare) / summary.best_welfare;
    }
  }
  return best;
}

std::optional<double> welfare_ratio(double optimum, double welfare) {
  if (welfare > 0) return optimum / welfare;
  if (std::abs(optimum) <= kTolerance) return 1.0;
  return std::nullopt;
}

void EquilibriumSummary::write_json(const Game& game, nlohmann::ordered_json& out) const {
  using Json = nlohmann::ordered_json;
  Json list = Json::array();
  for (const Equilibrium& e : equilibria) {
    list.push_back(
        {{"departures", departures_json(game, e.profile)}, {"welfare", e.welfare}, {"potential", e.potential}});
  }
  out["equilibria"] = std::move(list);
  out["equilibria_listed"] = listed_all;
  out["equilibrium_count"] = count_json(exact_count);
  out["equilibrium_count_exact"] = complete;
  out["social_optimum"] = social_optimum;
  out["social_optimum_proven"] = optimum_proven;
  out["price_of_anarchy"] = price_of_anarchy ? Json(*price_of_anarchy) : Json(nullptr);
  out["price_of_stability"] = price_of_stability ? Json(*price_of_stability) : Json(nullptr);
  if (price_of_anarchy_at_least) out["price_of_anarchy_at_least"] = *price_of_anarchy_at_least;
  if (price_of_stability_at_most) out["price_of_stability_at_most"] = *price_of_stability_at_most;
  if (exact_decisions) {
    out["exact_arithmetic"] = {{"decisions", exact_decisions->decisions},
                               {"fallbacks", exact_decisions->fallbacks},
                               {"dropped", exact_decisions->dropped}};
  }
}

std::vector<std::string> EquilibriumSummary::csv_columns() {
  return {"equilibrium_count",    "equilibrium_count_exact",    "poa",          "pos",         "worst_welfare",
          "worst_fuel_saving",    "worst_non_platooning_share", "poa_at_least", "pos_at_most", "social_optimum",
          "social_optimum_proven"};
}

std::vector<std::string> EquilibriumSummary::csv_cells(const Game& game) const {
  std::vector<std::string> cells{exact_count.text(), complete ? "true" : "false",
                                 price_of_anarchy ? format_number(*price_of_anarchy) : "",
                                 price_of_stability ? format_number(*price_of_stability) : ""};
  if (worst.empty()) {
    cells.insert(cells.end(), 3, "");
  } else {
    const Evaluation ev = evaluate(game, worst);
    cells.push_back(format_number(ev.welfare));
    cells.push_back(format_number(ev.fuel_saving));
    cells.push_back(format_number(ev.non_platooning_share));
  }
  // A stopped search's bounds, for studies that reach past what the count finishes.
  cells.push_back(price_of_anarchy_at_least ? format_number(*price_of_anarchy_at_least) : "");
  cells.push_back(price_of_stability_at_most ? format_number(*price_of_stability_at_most) : "");
  // W* for the study's comparisons of every solver against it (study/comparisons.cpp).
  cells.push_back(format_number(social_optimum));
  cells.push_back(optimum_proven ? "true" : "false");
  return cells;
}

void EquilibriumSummary::write_text(const Game&, std::ostream& out) const {
  out << "pure NE  " << exact_count.text() << (complete ? "" : " at least (the search was stopped)") << ", "
      << equilibria.size() << " listed\n";
  out << "W*       " << format_number(social_optimum) << " $" << (optimum_proven ? "" : " (best known, not proven)")
      << "\n";
  if (!worst.empty()) {
    const char* which = complete      ? ""
                        : best_proven ? " (the best proven, the worst known)"
                                      : " (the best and worst known)";
    out << "best NE  W = " << format_number(best_welfare) << " $, worst NE W = " << format_number(worst_welfare) << " $"
        << which << "\n";
  }
  auto ratio = [](const std::optional<double>& r) { return r ? format_number(*r) : std::string("not known"); };
  const char* given = complete && optimum_proven ? ""
                      : price_of_stability
                          ? " (PoA given only when every NE was seen; PoS exact: W* and the best NE are proven)"
                          : " (given only when every NE was seen and W* is proven)";
  out << "PoA      " << ratio(price_of_anarchy) << ", PoS " << ratio(price_of_stability) << given << "\n";
  if (price_of_anarchy_at_least || price_of_stability_at_most) {
    out << "bounds   PoA >= " << ratio(price_of_anarchy_at_least);
    if (!price_of_stability) out << ", PoS <= " << ratio(price_of_stability_at_most);
    out << " (from the best and worst NE known)\n";
  }
  if (exact_decisions) {
    out << "exact    " << exact_decisions->decisions << " NE decisions, " << exact_decisions->fallbacks
        << " in rationals (near-ties), " << exact_decisions->dropped << " NE within the tolerance only, dropped\n";
  }
}

std::vector<Profile> EquilibriumSummary::claimed_equilibria() const {
  std::vector<Profile> out;
  for (const Equilibrium& e : equilibria) out.push_back(e.profile);
  if (!worst.empty()) out.push_back(worst);
  return out;
}

SolverEntry enumerate_solver() {
  SolverEntry entry;
  entry.name = "enumerate";
  entry.description = "every pure NE, with W*, the price of anarchy and of stability";
  entry.exact = true;
  entry.profile_is_equilibrium = true;
  entry.options = {{"max-listed",
                    "most equilibria listed in the solution (all are counted)",
                    OptionSpec::Type::integer,
                    static_cast<std::int64_t>(kMaxListedEquilibria),
                    0,
                    1e7,
                    {}},
                   {"frontier-from",
                    "sub-games of at least this many vehicles are counted over the frontier (exact count, best and "
                    "worst NE; one listed) instead of listed; always above 64",
                    OptionSpec::Type::integer,
                    kCountFrom,
                    0,
                    1e9,
                    {}},
                   {"arithmetic",
                    "how NE are decided: tolerance (no move gains more than 1e-9 in doubles) or exact (no move "
                    "gains at all, in rationals of the file's decimals, as Gambit decides; needs every NE listed)",
                    OptionSpec::Type::choice,
                    std::string("tolerance"),
                    0,
                    0,
                    {"tolerance", "exact"}}};
  entry.csv_columns = EquilibriumSummary::csv_columns();
  entry.entry = solve_enumerate;
  return entry;
}

}  // namespace platoon
