#include "solvers/markov/dynamics_report.hpp"

#include <algorithm>
#include <numeric>
#include <sstream>

#include "solvers/report_format.hpp"

namespace platoon {
namespace {

/// Departures as "id@time" joined by spaces: one CSV cell without commas.
std::string departures_cell(const Game& game, const Profile& profile) {
  std::string out;
  for (int i = 0; i < game.vehicle_count(); ++i) {
    out +=
        (i ? " " : "") + game.vehicle(i).id + "@" + format_number(game.slot_time(profile[static_cast<std::size_t>(i)]));
  }
  return out;
}

}  // namespace

void write_end_distribution(const Game& game, const EndDistribution& d, nlohmann::ordered_json& out) {
  using Json = nlohmann::ordered_json;
  auto optional = [](const std::optional<double>& x) { return x ? Json(*x) : Json(nullptr); };
  out["rule"] = to_string(d.rule);
  out["reachable_profiles"] = d.reachable;
  out["complete"] = d.complete;
  if (!d.complete) {
    out["reason"] = d.message;
    return;
  }
  out["components"] = d.components;
  out["largest_component"] = d.largest_component;
  out["expected_welfare"] = d.expected_welfare;
  out["expected_potential"] = d.expected_potential;
  out["expected_moves"] = d.expected_moves;
  out["expected_revisions"] = d.expected_revisions;
  out["potential_max"] = optional(d.potential_max);
  out["potential_max_probability"] = optional(d.potential_max_probability);
  Json ends = Json::array();
  for (const EndPoint& e : d.ends) {
    ends.push_back({{"probability", e.probability},
                    {"welfare", e.welfare},
                    {"potential", e.potential},
                    {"departures", departures_json(game, e.profile)}});
  }
  out["end_points"] = std::move(ends);
  Json cycles = Json::array();
  for (const CyclingSink& c : d.cycles) {
    Json members = Json::array();
    for (std::size_t k = 0; k < c.profiles.size(); ++k) {
      members.push_back({{"probability", c.stationary[k]}, {"departures", departures_json(game, c.profiles[k])}});
    }
    cycles.push_back({{"probability", c.probability},
                      {"welfare", c.welfare},
                      {"potential", c.potential},
                      {"profiles", std::move(members)}});
  }
  out["sink_cycles"] = std::move(cycles);
}

void write_logit_dynamics(const Game& game, const LogitDynamics& d, nlohmann::ordered_json& out) {
  using Json = nlohmann::ordered_json;
  out["rule"] = "logit";
  out["profiles"] = d.profiles;
  out["complete"] = d.stop == StopReason::none;
  if (d.stop != StopReason::none) {
    out["stopped_by"] = to_string(d.stop);
    out["reason"] = d.message;
  }
  if (d.profiles == 0 || d.first_slots.empty()) return;
  out["transitions"] = d.transitions;
  out["potential_max"] = d.potential_max;
  out["maximisers"] = d.maximisers.size();
  Json maximisers = Json::array();
  for (std::size_t k = 0; k < d.maximisers.size() && k < 100; ++k) {
    maximisers.push_back(departures_json(game, d.profile(d.maximisers[k])));
  }
  out["maximiser_departures"] = std::move(maximisers);
  Json points = Json::array();
  for (const LogitPoint& p : d.points) {
    auto when = [](bool accurate, double x) { return accurate ? Json(x) : Json(nullptr); };
    Json point = {{"beta", p.beta},
                  {"expected_welfare", when(p.stationary_accurate, p.expected_welfare)},
                  {"expected_potential", when(p.stationary_accurate, p.expected_potential)},
                  {"maximiser_probability", when(p.stationary_accurate, p.maximiser_probability)},
                  {"hitting_time", when(p.hitting_accurate, p.hitting_time)},
                  {"closed_form_gap", when(p.stationary_accurate, p.closed_form_gap)},
                  {"method", to_string(p.method)}};
    if (p.method == LogitMethod::lu) {
      point["stationary_rcond"] = p.stationary_rcond;
      point["hitting_rcond"] = p.hitting_rcond;
    } else {
      point["balance_gap"] = p.balance_gap;
      point["hitting_solver"] = to_string(p.hitting_solver);
      if (p.hitting_solver == HittingSolver::conjugate_gradients) {
        point["iterations"] = p.iterations;
        point["hitting_residual"] = p.hitting_residual;
        point["hitting_error"] = p.hitting_error;
      }
    }
    if (!p.stationary_accurate || !p.hitting_accurate) {
      point["reason"] =
          "the chain's time scales part by more than double precision resolves (condition estimate "
          "below " +
          format_number(kMinRcond) + "): a smaller beta";
    }
    points.push_back(std::move(point));
  }
  out["points"] = std::move(points);
}

std::string end_points_csv(const Game& game, const EndDistribution& d) {
  std::vector<std::size_t> order(d.ends.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return d.ends[a].probability > d.ends[b].probability; });
  std::ostringstream out;
  out << "rank,probability,welfare,potential,potential_max,departures\n";
  for (std::size_t r = 0; r < order.size(); ++r) {
    const EndPoint& e = d.ends[order[r]];
    const std::string at_max =
        d.potential_max ? (e.potential >= *d.potential_max - kTolerance ? "true" : "false") : std::string();
    out << r + 1 << "," << format_number(e.probability) << "," << format_number(e.welfare) << ","
        << format_number(e.potential) << "," << at_max << "," << departures_cell(game, e.profile) << "\n";
  }
  return out.str();
}

std::string logit_csv(const LogitDynamics& d) {
  std::ostringstream out;
  out << "beta,expected_welfare,expected_potential,maximiser_probability,hitting_time,closed_form_gap\n";
  // Figures of a solve that cannot be trusted are empty cells, never numbers.
  for (const LogitPoint& p : d.points) {
    auto when = [](bool accurate, double x) { return accurate ? format_number(x) : std::string(); };
    out << format_number(p.beta) << "," << when(p.stationary_accurate, p.expected_welfare) << ","
        << when(p.stationary_accurate, p.expected_potential) << ","
        << when(p.stationary_accurate, p.maximiser_probability) << "," << when(p.hitting_accurate, p.hitting_time)
        << "," << when(p.stationary_accurate, p.closed_form_gap) << "\n";
  }
  return out.str();
}

}  // namespace platoon
