#include <algorithm>
#include <bit>
#include <numeric>

#include "model/evaluation.hpp"
#include "model/game_state.hpp"
#include "model/subgames.hpp"
#include "solvers/fleet/fleet.hpp"
#include "solvers/fleet/fleet_response.hpp"
#include "solvers/markov/random_order.hpp"
#include "solvers/report_format.hpp"

namespace platoon {
namespace {

/// The fleet NE of one group, over its slots in time order. A truck's move changes its
/// fleet's utility only at the slot it leaves and the one it goes to, so once both are
/// decided the change is exact: a partial profile is dropped at the first truck whose move
/// would gain its fleet more than the tolerance. Complete candidates still face every
/// fleet's joint best response (a joint change can gain where no single move does).
class FleetSearch {
 public:
  FleetSearch(const Game& game, const Subgame& sub, const Players& players, GameState& state, FleetResponder& responder,
              StopWatch& watch, std::size_t max_listed)
      : game_(game),
        sub_(sub),
        players_(players),
        state_(state),
        responder_(responder),
        watch_(watch),
        max_listed_(max_listed),
        slot_(static_cast<std::size_t>(sub.size()), -1),
        stay_(static_cast<std::size_t>(sub.size()), 0.0) {
    // Fleets of the group, numbered locally.
    std::vector<int> local(static_cast<std::size_t>(players.count()), -1);
    for (int m = 0; m < sub.size(); ++m) {
      const int p = players.player_of(sub.vehicles[static_cast<std::size_t>(m)]);
      if (local[static_cast<std::size_t>(p)] < 0) {
        local[static_cast<std::size_t>(p)] = static_cast<int>(fleets_.size());
        fleets_.push_back(p);
      }
      fleet_of_.push_back(local[static_cast<std::size_t>(p)]);
    }
    const std::size_t cells = static_cast<std::size_t>(sub.slot_span()) * static_cast<std::size_t>(sub.edge_count);
    counts_.assign(cells, 0);
    mates_.assign(cells * fleets_.size(), 0);
    // cap_[u][q]: the most f(c + 1) + q' (f(c + 1) - f(c)) can be over c <= u others of
    // whom q' <= min(c, q) are fleet-mates: what one metre of an edge is worth to a fleet
    // when its truck joins there.
    const std::size_t n = static_cast<std::size_t>(sub.size());
    cap_.assign((n + 1) * (n + 1), -1e308);
    for (std::size_t u = 0; u <= n; ++u) {
      for (std::size_t q = 0; q <= n; ++q) {
        double best = -1e308;
        // c others and the truck itself: at most the game's vehicles.
        const std::size_t most = std::min(u, static_cast<std::size_t>(game.vehicle_count()) - 1);
        for (std::size_t c = 0; c <= most; ++c) {
          const double joined = game.saving(static_cast<int>(c) + 1);
          const double more = joined - game.saving(static_cast<int>(c));
          const double mates = static_cast<double>(std::min(c, q));
          best = std::max({best, joined, joined + mates * more});
        }
        cap_[u * (n + 1) + q] = best;
      }
    }
    for (int m = 0; m < sub.size(); ++m) {
      std::uint64_t mates = 0;
      for (int r = 0; r < sub.size(); ++r) {
        if (r != m && fleet_of_[static_cast<std::size_t>(r)] == fleet_of_[static_cast<std::size_t>(m)])
          mates |= std::uint64_t{1} << r;
      }
      mates_of_.push_back(mates);
      // The others whose windows open before m's closes: who could meet m after a slot.
      std::uint64_t reach = 0;
      for (int r = 0; r < sub.size(); ++r) {
        if (r != m && game.first_slot(sub.vehicles[static_cast<std::size_t>(r)]) <=
                          game.last_slot(sub.vehicles[static_cast<std::size_t>(m)]))
          reach |= std::uint64_t{1} << r;
      }
      reach_.push_back(reach);
    }
  }

  bool run(LocalSet& out) {
    out_ = &out;
    undecided_ = sub_.all;
    best_before_.assign(static_cast<std::size_t>(sub_.slot_span()) + 1,
                        std::vector<double>(static_cast<std::size_t>(sub_.size()), -1e308));
    return at_slot(0, 0);
  }

 private:
  std::size_t cell(int k, int e) const {
    return static_cast<std::size_t>(k) * static_cast<std::size_t>(sub_.edge_count) + static_cast<std::size_t>(e);
  }
  std::size_t mate_cell(int fleet, int k, int e) const {
    return static_cast<std::size_t>(fleet) * counts_.size() + cell(k, e);
  }

  /// What member m at slot index k is worth to its fleet, against m nowhere: its own
  /// utility and what its fleet-mates there gain by its company (`inside`: m is counted).
  double value(int m, int k, bool inside) const {
    const auto& path = sub_.paths[static_cast<std::size_t>(m)];
    const auto& lengths = sub_.lengths[static_cast<std::size_t>(m)];
    const int self = inside ? 1 : 0;
    const int fleet = fleet_of_[static_cast<std::size_t>(m)];
    double v = -sub_.deviation(m, k);
    for (std::size_t j = 0; j < path.size(); ++j) {
      const int c = counts_[cell(k, path[j])] - self;
      const int q = mates_[mate_cell(fleet, k, path[j])] - self;
      const double joined = game_.saving(c + 1);
      v += (joined + q * (joined - game_.saving(c))) * lengths[j];
    }
    return v;
  }

  void place(int m, int k, int delta) {
    const int fleet = fleet_of_[static_cast<std::size_t>(m)];
    for (int e : sub_.paths[static_cast<std::size_t>(m)]) {
      counts_[cell(k, e)] += delta;
      mates_[mate_cell(fleet, k, e)] += delta;
    }
    slot_[static_cast<std::size_t>(m)] = delta > 0 ? k : -1;
  }

  /// With the group at slot index k final: members there must not gain their fleet by
  /// going back to a decided slot, members decided before must not gain it by coming to
  /// k, and the undecided remember their best decided slot in `next`.
  bool consistent(int k, std::uint64_t group, std::vector<double>& next) {
    const std::vector<double>& before = best_before_[static_cast<std::size_t>(k)];
    next = before;
    for (std::uint64_t present = sub_.in_window[static_cast<std::size_t>(k)]; present != 0; present &= present - 1) {
      const int m = std::countr_zero(present);
      const bool inside = (group >> m) & 1;
      const double v = value(m, k, inside);
      if (inside) {
        stay_[static_cast<std::size_t>(m)] = v;
        if (before[static_cast<std::size_t>(m)] > v + kTolerance) return false;
      } else if (slot_[static_cast<std::size_t>(m)] >= 0) {
        if (v > stay_[static_cast<std::size_t>(m)] + kTolerance) return false;
      } else {
        next[static_cast<std::size_t>(m)] = std::max(before[static_cast<std::size_t>(m)], v);
      }
    }
    return true;
  }

  /// The most member m could be worth to its fleet at a slot after slot index k, with
  /// `undecided` (a superset of) the members still free to join it there.
  double ceiling_after(int m, int k, std::uint64_t undecided) const {
    const std::uint64_t rivals = undecided & reach_[static_cast<std::size_t>(m)];
    const std::size_t n = static_cast<std::size_t>(sub_.size());
    double ceiling = 0;
    const auto& path = sub_.paths[static_cast<std::size_t>(m)];
    const auto& lengths = sub_.lengths[static_cast<std::size_t>(m)];
    for (std::size_t j = 0; j < path.size(); ++j) {
      const std::uint64_t users = sub_.users[static_cast<std::size_t>(path[j])] & rivals;
      const auto u = static_cast<std::size_t>(std::popcount(users));
      const auto q = static_cast<std::size_t>(std::popcount(users & mates_of_[static_cast<std::size_t>(m)]));
      ceiling += cap_[u * (n + 1) + q] * lengths[j];
    }
    return ceiling - sub_.least_cost(m, k + 1);
  }

  /// A member that waits past slot k leaves later at a worth no better than ceiling_after;
  /// if a decided slot already beats that, its move would certainly gain its fleet.
  bool waiting_can_stay(int k, std::uint64_t waiting, std::uint64_t undecided, const std::vector<double>& best_now) {
    for (std::uint64_t w = waiting; w != 0; w &= w - 1) {
      const int m = std::countr_zero(w);
      if (best_now[static_cast<std::size_t>(m)] > ceiling_after(m, k, undecided) + kTolerance) return false;
    }
    return true;
  }

  bool at_slot(int k, std::uint64_t waiting) {
    if (k == sub_.slot_span()) return record();
    const std::uint64_t available = waiting | sub_.starts[static_cast<std::size_t>(k)];
    const std::uint64_t must = available & sub_.ends[static_cast<std::size_t>(k)];
    std::vector<int> free;
    for (std::uint64_t rest = available & ~must; rest != 0; rest &= rest - 1) free.push_back(std::countr_zero(rest));
    for (std::uint64_t m = must; m != 0; m &= m - 1) place(std::countr_zero(m), k, 1);
    const bool ok = choose(k, free, 0, must, available & ~must);
    for (std::uint64_t m = must; m != 0; m &= m - 1) place(std::countr_zero(m), k, -1);
    return ok;
  }

  bool choose(int k, const std::vector<int>& free, std::size_t next, std::uint64_t group, std::uint64_t waiting) {
    if (next == free.size()) {
      if (watch_.count_node()) return false;
      std::vector<double>& best = best_before_[static_cast<std::size_t>(k) + 1];
      if (!consistent(k, group, best)) return true;
      if (!waiting_can_stay(k, waiting, undecided_ & ~group, best)) return true;
      const std::uint64_t saved = undecided_;
      undecided_ &= ~group;
      const bool ok = at_slot(k + 1, waiting);
      undecided_ = saved;
      return ok;
    }
    const int m = free[next];
    const std::uint64_t bit = std::uint64_t{1} << m;
    // Letting m wait is hopeless when a decided slot already beats the most it could get
    // later: the whole subtree of choices below goes at once.
    const bool may_wait = best_before_[static_cast<std::size_t>(k)][static_cast<std::size_t>(m)] <=
                          ceiling_after(m, k, undecided_) + kTolerance;
    if (may_wait && !choose(k, free, next + 1, group, waiting)) return false;
    place(m, k, 1);
    const bool ok = choose(k, free, next + 1, group | bit, waiting & ~bit);
    place(m, k, -1);
    return ok;
  }

  /// A complete candidate: every fleet of more than one truck answers it exactly.
  bool record() {
    for (int m = 0; m < sub_.size(); ++m)
      state_.move(sub_.vehicles[static_cast<std::size_t>(m)], sub_.first_slot + slot_[static_cast<std::size_t>(m)]);
    for (int p : fleets_) {
      if (players_.members(p).size() < 2) continue;
      const std::optional<bool> gains = responder_.improvable(state_, p, watch_);
      if (!gains) return false;
      if (*gains) return true;
    }
    LocalEquilibrium e;
    e.slots.resize(static_cast<std::size_t>(sub_.size()));
    double fuel = 0, deviation = 0, edge_potential = 0;
    for (int m = 0; m < sub_.size(); ++m) {
      const int i = sub_.vehicles[static_cast<std::size_t>(m)];
      e.slots[static_cast<std::size_t>(m)] = state_.slot_of(i);
      const double beta = game_.deviation(i, state_.slot_of(i));
      fuel += state_.utility(i) + beta;
      deviation += beta;
    }
    for (int k = 0; k < sub_.slot_span(); ++k) {
      for (int e2 = 0; e2 < sub_.edge_count; ++e2) {
        const int c = counts_[cell(k, e2)];
        if (c > 0) edge_potential += game_.potential_term(c) * sub_.edge_lengths[static_cast<std::size_t>(e2)];
      }
    }
    e.welfare = fuel - deviation;
    e.potential = edge_potential - deviation;
    out_->count += 1;
    if (e.welfare > out_->best.welfare) out_->best = e;
    if (e.welfare < out_->worst.welfare) out_->worst = e;
    if (out_->listed.size() < max_listed_) out_->listed.push_back(std::move(e));
    return true;
  }

  const Game& game_;
  const Subgame& sub_;
  const Players& players_;
  GameState& state_;
  FleetResponder& responder_;
  StopWatch& watch_;
  const std::size_t max_listed_;
  std::vector<int> fleets_;    // local fleet -> player
  std::vector<int> fleet_of_;  // member -> local fleet
  std::vector<int> counts_;    // per slot index and local edge: every member
  std::vector<int> mates_;     // per local fleet, slot index and local edge
  std::vector<int> slot_;      // per member: slot index, -1 undecided
  std::vector<double> stay_;   // per decided member: its worth to its fleet where it is
  std::vector<std::vector<double>> best_before_;
  std::vector<double> cap_;              // see the constructor
  std::vector<std::uint64_t> mates_of_;  // per member: its fleet-mates in the group
  std::vector<std::uint64_t> reach_;     // per member: see the constructor
  std::uint64_t undecided_ = 0;          // members without a slot yet
  LocalSet* out_ = nullptr;
};

/// Random-order fleet best response: each fleet revises with probability 1 / fleets.
class FleetRevision : public RevisionProcess {
 public:
  FleetRevision(const Game& game, FleetResponder& responder, StopWatch& watch)
      : game_(game), responder_(responder), watch_(watch) {}
  int width() const override { return game_.vehicle_count(); }
  void steps(std::span<const int> from, StepList& out) override {
    const Players& players = responder_.players();
    GameState state(game_, Profile(from.begin(), from.end()));
    Profile to(from.begin(), from.end());
    const double share = 1.0 / players.count();
    for (int p = 0; p < players.count(); ++p) {
      // A stopped watch also stops the exploration, which reports it.
      const std::optional<FleetResponse> r = responder_.respond(state, p, watch_);
      if (!r || !r->moved) continue;
      const std::vector<int>& members = players.members(p);
      for (std::size_t j = 0; j < members.size(); ++j) to[static_cast<std::size_t>(members[j])] = r->slots[j];
      out.add(to, share);
      for (int i : members) to[static_cast<std::size_t>(i)] = from[static_cast<std::size_t>(i)];
    }
  }

 private:
  const Game& game_;
  FleetResponder& responder_;
  StopWatch& watch_;
};

Result solve_fleet_enumerate(const Game& game, const Options& options, const Hooks& hooks) {
  StopWatch watch(options.limits, hooks.cancel);
  const std::size_t max_listed = static_cast<std::size_t>(options.values.get_integer("max-listed"));
  FleetResponder responder(game, Players::by_fleet(game));
  const Players& players = responder.players();
  Result result;
  const std::vector<std::vector<int>> groups = fleet_groups(game, players);
  std::vector<LocalSet> sets(groups.size());
  GameState state(game, game.preferred_profile());
  for (std::size_t g = 0; g < groups.size() && result.stop == StopReason::none; ++g) {
    if (static_cast<int>(groups[g].size()) > kMaxSubgameVehicles) {
      result.stop = StopReason::size_cap;
      result.message = "a group of " + std::to_string(groups[g].size()) +
                       " vehicles that interact (fleets join sub-games) exceeds the fleet search's " +
                       std::to_string(kMaxSubgameVehicles);
      break;
    }
    const Subgame sub = make_subgame(game, groups[g]);
    FleetSearch search(game, sub, players, state, responder, watch, max_listed);
    if (!search.run(sets[g])) mark_stopped(result, watch);
  }
  auto summary = std::make_shared<FleetEquilibriumSummary>();
  summary->fleets = players.count();
  const std::optional<Profile> best =
      join_equilibria(game, groups, sets, false, max_listed, hooks, watch, result, *summary);
  result.profile = best ? *best : game.preferred_profile();
  if (!best && summary->complete) {
    // No fleet NE: where fleet best-response play ends up instead.
    FleetRevision process(game, responder, watch);
    summary->sinks =
        end_distribution(game, process, game.preferred_profile(), RevisionRule::best,
                         static_cast<std::int64_t>(options.values.get_integer("max-states")), std::nullopt, watch);
    const EndDistribution& d = *summary->sinks;
    if (!d.complete && result.stop == StopReason::none) {
      result.stop = d.stop;
      result.message = d.message;
    }
    double most = -1;
    for (const CyclingSink& c : d.cycles) {
      for (std::size_t s = 0; s < c.profiles.size(); ++s) {
        if (c.probability * c.stationary[s] > most) {
          most = c.probability * c.stationary[s];
          result.profile = c.profiles[s];
        }
      }
    }
  }
  result.status = result.stop == StopReason::none ? Status::optimal : Status::limit_reached;
  result.report = std::move(summary);
  result.stats.nodes = watch.nodes();
  result.stats.seconds = watch.seconds();
  return result;
}

}  // namespace

std::vector<std::vector<int>> fleet_groups(const Game& game, const Players& players) {
  std::vector<int> parent(static_cast<std::size_t>(game.vehicle_count()));
  std::iota(parent.begin(), parent.end(), 0);
  const auto root = [&](int i) {
    while (parent[static_cast<std::size_t>(i)] != i)
      i = parent[static_cast<std::size_t>(i)] = parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(i)])];
    return i;
  };
  const auto unite = [&](int a, int b) {
    a = root(a);
    b = root(b);
    if (a != b) parent[static_cast<std::size_t>(std::max(a, b))] = std::min(a, b);
  };
  for (const std::vector<int>& sub : independent_subgames(game)) {
    for (int i : sub) unite(sub.front(), i);
  }
  for (int p = 0; p < players.count(); ++p) {
    for (int i : players.members(p)) unite(players.members(p).front(), i);
  }
  std::vector<std::vector<int>> groups;
  std::vector<int> index(parent.size(), -1);
  for (int i = 0; i < game.vehicle_count(); ++i) {
    const int r = root(i);
    if (index[static_cast<std::size_t>(r)] < 0) {
      index[static_cast<std::size_t>(r)] = static_cast<int>(groups.size());
      groups.emplace_back();
    }
    groups[static_cast<std::size_t>(index[static_cast<std::size_t>(r)])].push_back(i);
  }
  return groups;
}

void FleetEquilibriumSummary::write_json(const Game& game, nlohmann::ordered_json& out) const {
  using Json = nlohmann::ordered_json;
  out["fleets"] = fleets;
  EquilibriumSummary::write_json(game, out);
  if (!sinks) {
    out["sinks"] = nullptr;
    return;
  }
  Json list = Json::array();
  for (const CyclingSink& c : sinks->cycles) {
    Json profiles = Json::array();
    for (std::size_t s = 0; s < c.profiles.size(); ++s)
      profiles.push_back({{"departures", departures_json(game, c.profiles[s])}, {"stationary", c.stationary[s]}});
    list.push_back({{"probability", c.probability},
                    {"expected_welfare", c.welfare},
                    {"expected_potential", c.potential},
                    {"profiles", std::move(profiles)}});
  }
  out["sinks"] = {{"from", "random-order fleet best response from s = t"},
                  {"reachable_profiles", sinks->reachable},
                  {"complete", sinks->complete},
                  {"expected_welfare", sinks->expected_welfare},
                  {"cycles", std::move(list)}};
}

std::vector<std::string> FleetEquilibriumSummary::csv_columns() {
  std::vector<std::string> columns = EquilibriumSummary::csv_columns();
  columns.insert(columns.begin(), "fleets");
  columns.push_back("sink_count");
  return columns;
}

std::vector<std::string> FleetEquilibriumSummary::csv_cells(const Game& game) const {
  std::vector<std::string> cells = EquilibriumSummary::csv_cells(game);
  cells.insert(cells.begin(), std::to_string(fleets));
  cells.push_back(sinks ? std::to_string(sinks->cycles.size() + sinks->ends.size()) : "");
  return cells;
}

void FleetEquilibriumSummary::write_text(const Game& game, std::ostream& out) const {
  out << "fleets   " << fleets << " (the NE below are fleet-level: no fleet gains by any joint change)\n";
  EquilibriumSummary::write_text(game, out);
  if (!sinks) return;
  out << "no fleet NE: fleet best-response play from s = t ends in " << sinks->cycles.size() << " cycling sink"
      << (sinks->cycles.size() == 1 ? "" : "s") << " (" << sinks->reachable << " profiles reachable"
      << (sinks->complete ? "" : ", exploration cut short") << "), expected W "
      << format_number(sinks->expected_welfare) << " $\n";
  for (const CyclingSink& c : sinks->cycles) {
    out << "  sink of " << c.profiles.size() << " profiles, probability " << format_number(c.probability)
        << ", expected W " << format_number(c.welfare) << " $\n";
  }
}

SolverEntry fleet_enumerate_solver() {
  SolverEntry entry;
  entry.name = "fleet-enumerate";
  entry.description = "every fleet-level pure NE, with W*, the fleet PoA and PoS; sink equilibria when none";
  entry.exact = true;
  entry.fleet_players = true;
  entry.options = {{"max-listed",
                    "most equilibria listed in the solution (all are counted)",
                    OptionSpec::Type::integer,
                    static_cast<std::int64_t>(kMaxListedEquilibria),
                    0,
                    1e7,
                    {}},
                   {"max-states",
                    "most profiles explored for the sinks when there is no fleet NE",
                    OptionSpec::Type::integer,
                    static_cast<std::int64_t>(kDefaultMaxStates),
                    1,
                    1e9,
                    {}}};
  entry.csv_columns = FleetEquilibriumSummary::csv_columns();
  entry.entry = solve_fleet_enumerate;
  return entry;
}

}  // namespace platoon
