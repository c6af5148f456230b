#include "solvers/solution_json.hpp"

#include <cmath>
#include <unordered_map>

#include "model/errors.hpp"
#include "model/game_state.hpp"
#include "model/json_reader.hpp"
#include "solvers/report_format.hpp"

namespace platoon {
namespace {

using Json = nlohmann::ordered_json;

/// One member per vehicle, keyed by id, in file order.
template <class ValueOf>
Json per_vehicle(const Game& game, ValueOf value_of) {
  Json out = Json::object();
  for (int i = 0; i < game.vehicle_count(); ++i)
    append_member(out, game.vehicle(i).id, value_of(static_cast<std::size_t>(i)));
  return out;
}

}  // namespace

Json profile_to_json(const Game& game, const Profile& profile, const Evaluation& ev) {
  Json out;
  out["departures"] = departures_json(game, profile);
  out["utilities"] = per_vehicle(game, [&](std::size_t i) { return ev.utilities[i]; });
  out["welfare"] = ev.welfare;
  out["potential"] = ev.potential;
  out["fuel_saving"] = ev.fuel_saving;
  out["deviation_cost"] = ev.deviation_cost;
  out["non_platooning_share"] = ev.non_platooning_share;
  Json platoons = Json::array();
  const RoadTree& net = game.network();
  for (const Platoon& p : ev.platoons) {
    Json item;
    item["departure"] = game.slot_time(p.slot);
    Json members = Json::array();
    for (int i : p.vehicles) members.push_back(game.vehicle(i).id);
    item["vehicles"] = std::move(members);
    Json edges = Json::array();
    for (const SubPlatoon& sp : p.edges) {
      edges.push_back({{"from", net.segment(sp.edge).from}, {"to", net.segment(sp.edge).to}, {"size", sp.size}});
    }
    item["edges"] = std::move(edges);
    platoons.push_back(std::move(item));
  }
  out["platoons"] = std::move(platoons);
  return out;
}

Json solution_to_json(const Game& game, const std::string& solver, const Result& result, bool with_trace) {
  Json out;
  out["format"] = "platoon-solution/1";
  out["instance"] = game.instance().name;
  out["solver"] = solver;
  out["status"] = to_string(result.status);
  const Evaluation ev = evaluate(game, result.profile);
  const Json figures = profile_to_json(game, result.profile, ev);
  for (const auto& [key, value] : figures.items()) out[key] = value;
  if (result.bound) out["bound"] = *result.bound;
  if (result.stop != StopReason::none) out["stopped_by"] = to_string(result.stop);
  if (!result.message.empty()) out["message"] = result.message;
  if (result.report) result.report->write_json(game, out);
  Json stats;
  stats["seconds"] = result.stats.seconds;
  stats["rounds"] = result.stats.rounds;
  stats["moves"] = result.stats.moves;
  stats["nodes"] = result.stats.nodes;
  out["stats"] = std::move(stats);
  if (with_trace) {
    Json trace = Json::array();
    for (const Move& m : result.trace) {
      trace.push_back({{"round", m.round},
                       {"vehicle", game.vehicle(m.vehicle).id},
                       {"from", game.slot_time(m.from)},
                       {"to", game.slot_time(m.to)},
                       {"potential", m.potential}});
    }
    out["trace"] = std::move(trace);
  }
  return out;
}

Json evaluation_to_json(const Game& game, const Profile& profile) {
  const Evaluation ev = evaluate(game, profile);
  Json report;
  report["format"] = "platoon-evaluation/1";
  report["instance"] = game.instance().name;
  const Json figures = profile_to_json(game, profile, ev);
  for (const auto& [key, value] : figures.items()) report[key] = value;
  const std::vector<Improvement> better = improvements(game, profile);
  report["equilibrium"] = better.empty();
  Json list = Json::array();
  for (const Improvement& imp : better) {
    list.push_back({{"vehicle", game.vehicle(imp.vehicle).id},
                    {"from", game.slot_time(profile[static_cast<std::size_t>(imp.vehicle)])},
                    {"to", game.slot_time(imp.slot)},
                    {"gain", imp.gain}});
  }
  report["improvements"] = std::move(list);
  return report;
}

Profile parse_solution_profile(const Game& game, const std::string& text) {
  const nlohmann::json doc = parse_strict_json(text);
  if (!doc.is_object()) throw InvalidInput("(top)", "must be an object");
  auto format = doc.find("format");
  if (format == doc.end()) throw InvalidInput("format", "is required but missing");
  if (!format->is_string() || format->get<std::string>() != "platoon-solution/1") {
    throw InvalidInput("format", "expected \"platoon-solution/1\"");
  }
  auto found = doc.find("departures");
  if (found == doc.end()) throw InvalidInput("departures", "is required but missing");
  if (!found->is_object()) throw InvalidInput("departures", "must be an object mapping vehicle ids to departure times");
  std::unordered_map<std::string, int> index;
  for (int i = 0; i < game.vehicle_count(); ++i) index.emplace(game.vehicle(i).id, i);
  Profile profile(static_cast<std::size_t>(game.vehicle_count()), -1);
  for (auto it = found->begin(); it != found->end(); ++it) {
    const std::string at = "departures." + it.key();
    auto v = index.find(it.key());
    if (v == index.end()) throw InvalidInput(at, "no vehicle of the instance has this id");
    const double time = json_number(it.value(), at);
    const int slot = game.find_slot(time);
    const int i = v->second;
    if (slot < 0) throw InvalidInput(at, "departure is not a slot (a preferred time of some vehicle)");
    if (!game.allows(i, slot)) throw InvalidInput(at, "departure lies outside the vehicle's window");
    profile[static_cast<std::size_t>(i)] = slot;
  }
  for (int i = 0; i < game.vehicle_count(); ++i) {
    if (profile[static_cast<std::size_t>(i)] < 0) {
      throw InvalidInput("departures", "vehicle \"" + game.vehicle(i).id + "\" has no departure");
    }
  }
  return profile;
}

}  // namespace platoon
