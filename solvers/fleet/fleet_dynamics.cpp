#include <optional>
#include <unordered_map>

#include "model/evaluation.hpp"
#include "model/game_state.hpp"
#include "solvers/fleet/fleet.hpp"
#include "solvers/fleet/fleet_response.hpp"
#include "solvers/report_format.hpp"

namespace platoon {
namespace {

std::uint64_t profile_hash(const Profile& profile, int next) {
  std::uint64_t h = 0x9e3779b97f4a7c15ULL ^ static_cast<std::uint64_t>(next);
  for (int s : profile) h = (h ^ static_cast<std::uint64_t>(s)) * 0x100000001b3ULL + (h >> 29);
  return h;
}

/// The profiles after each move with the fleet to revise next: the sweep is deterministic,
/// so meeting one again means play goes round for ever.
class Visited {
 public:
  /// The move after which (profile, next) was met before (-1: the start), or nullopt (and
  /// it is recorded as met after move `index`).
  std::optional<long long> visit(const Profile& profile, int next, long long index) {
    auto& bucket = seen_[profile_hash(profile, next)];
    for (const auto& [at, n] : bucket) {
      if (n == next && profiles_[static_cast<std::size_t>(at)] == profile)
        return indices_[static_cast<std::size_t>(at)];
    }
    bucket.emplace_back(static_cast<long long>(profiles_.size()), next);
    profiles_.push_back(profile);
    indices_.push_back(index);
    return std::nullopt;
  }

 private:
  std::unordered_map<std::uint64_t, std::vector<std::pair<long long, int>>> seen_;
  std::vector<Profile> profiles_;
  std::vector<long long> indices_;
};

Result solve_fleet_best_response(const Game& game, const Options& options, const Hooks& hooks) {
  StopWatch watch(options.limits, hooks.cancel);
  FleetResponder responder(game, Players::by_fleet(game));
  const Players& players = responder.players();
  GameState state(game, game.preferred_profile());
  auto report = std::make_shared<FleetDynamicsReport>();
  report->fleets = players.count();
  Result result;
  result.status = Status::equilibrium;
  for (int p = 0; p < players.count(); ++p) {
    if (static_cast<int>(players.members(p).size()) > kMaxFleetTrucks) {
      result.status = Status::limit_reached;
      result.stop = StopReason::size_cap;
      result.message = fleet_size_message(players, p);
    }
  }
  const bool record = options.trace || hooks.on_move;
  std::vector<FleetMove> moves;  // since the start, to print a cycle
  Visited visited;
  visited.visit(state.profile(), 0, -1);
  bool changed = result.status != Status::limit_reached;
  while (changed) {
    if (watch.should_stop() || watch.count_node()) {
      mark_stopped(result, watch);
      break;
    }
    ++result.stats.rounds;
    changed = false;
    for (int p = 0; p < players.count() && result.status == Status::equilibrium; ++p) {
      const std::optional<FleetResponse> r = responder.respond(state, p, watch);
      if (!r) {
        mark_stopped(result, watch);
        break;
      }
      if (!r->moved) continue;
      changed = true;
      const std::vector<int>& members = players.members(p);
      for (std::size_t j = 0; j < members.size(); ++j) {
        const int from = state.slot_of(members[j]);
        if (from == r->slots[j]) continue;
        state.move(members[j], r->slots[j]);
        ++result.stats.moves;
        if (record) {
          Move m{static_cast<int>(result.stats.rounds), members[j], from, r->slots[j],
                 evaluate(game, state.profile()).potential};
          if (options.trace) result.trace.push_back(m);
          if (hooks.on_move) hooks.on_move(m);
        }
      }
      ++report->fleet_moves;
      // W is evaluated only for the moves of a cycle, once it is known.
      moves.push_back(FleetMove{static_cast<int>(result.stats.rounds), p, state.profile(), r->value - r->current, 0});
      const long long index = static_cast<long long>(moves.size()) - 1;
      const auto earlier = visited.visit(state.profile(), (p + 1) % players.count(), index);
      if (earlier) {
        result.status = Status::cycle;
        report->cycle.assign(moves.begin() + *earlier + 1, moves.end());
        for (FleetMove& m : report->cycle) m.welfare = evaluate(game, m.after).welfare;
      }
    }
    if (result.status != Status::equilibrium) break;
  }
  result.profile = state.profile();
  report->programs = responder.programs();
  result.report = std::move(report);
  result.stats.nodes = watch.nodes();
  result.stats.seconds = watch.seconds();
  return result;
}

}  // namespace

std::vector<std::string> FleetDynamicsReport::csv_columns() { return {"fleets", "fleet_moves", "cycle_length"}; }

std::vector<std::string> FleetDynamicsReport::csv_cells(const Game&) const {
  return {std::to_string(fleets), std::to_string(fleet_moves), cycle.empty() ? "" : std::to_string(cycle.size())};
}

void FleetDynamicsReport::write_json(const Game& game, nlohmann::ordered_json& out) const {
  using Json = nlohmann::ordered_json;
  const Players players = Players::by_fleet(game);
  out["fleets"] = fleets;
  out["fleet_moves"] = fleet_moves;
  out["fleet_programs"] = programs;
  if (cycle.empty()) {
    out["cycle"] = nullptr;
    return;
  }
  Json steps = Json::array();
  for (const FleetMove& m : cycle) {
    Json departures = Json::object();
    for (int i : players.members(m.fleet))
      append_member(departures, game.vehicle(i).id, game.slot_time(m.after[static_cast<std::size_t>(i)]));
    steps.push_back({{"round", m.round},
                     {"fleet", players.name(m.fleet)},
                     {"departures", std::move(departures)},
                     {"gain", m.gain},
                     {"welfare", m.welfare}});
  }
  out["cycle"] = std::move(steps);
}

void FleetDynamicsReport::write_text(const Game& game, std::ostream& out) const {
  const Players players = Players::by_fleet(game);
  out << "fleets   " << fleets << ", " << fleet_moves << " fleet moves, " << programs << " fleet programs\n";
  if (cycle.empty()) return;
  out << "cycle    " << cycle.size() << " fleet moves that return to the same profile:\n";
  for (const FleetMove& m : cycle) {
    out << "  round " << m.round << ": fleet " << players.name(m.fleet) << " ->";
    for (int i : players.members(m.fleet))
      out << " " << game.vehicle(i).id << "@" << format_number(game.slot_time(m.after[static_cast<std::size_t>(i)]));
    out << " (gains " << format_number(m.gain) << " $, W = " << format_number(m.welfare) << " $)\n";
  }
}

SolverEntry fleet_best_response_solver() {
  SolverEntry entry;
  entry.name = "fleet-best-response";
  entry.description = "Algorithm 1 for fleet owners: exact joint best responses, cycles detected";
  entry.fleet_players = true;
  entry.csv_columns = FleetDynamicsReport::csv_columns();
  entry.entry = solve_fleet_best_response;
  return entry;
}

}  // namespace platoon
