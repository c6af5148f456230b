// `platoon network`: the network game of one file (docs/explanation/network-game.md).
#include <iomanip>
#include <sstream>

#include "cli/commands.hpp"
#include "model/errors.hpp"
#include "model/network_instance.hpp"
#include "solvers/network/network_dynamics.hpp"

namespace platoon::cli {
namespace {

using Json = nlohmann::ordered_json;

/// A plan profile with every truck's departures and figures.
Json plans_json(const NetworkGame& game, const PlanProfile& profile) {
  const NetworkEvaluation ev = evaluate(game, profile);
  const RoadNetwork& net = game.instance().network;
  Json trucks = Json::array();
  for (int i = 0; i < game.truck_count(); ++i) {
    const TruckPlan& plan = profile[static_cast<std::size_t>(i)];
    Json hubs = Json::array();
    for (std::size_t j = 0; j < plan.departures.size(); ++j) {
      const int node = net.edge(game.truck(i).route[static_cast<std::size_t>(game.waits_at(i)[j])]).from;
      hubs.push_back({{"hub", net.node_name(node)}, {"departure", plan.departures[j]}});
    }
    trucks.push_back({{"id", game.truck(i).id},
                      {"departure", game.slot_time(i, plan.origin_slot)},
                      {"hubs", hubs},
                      {"fuel_saving", ev.fuel_savings[static_cast<std::size_t>(i)]},
                      {"cost", ev.costs[static_cast<std::size_t>(i)]},
                      {"utility", ev.utilities[static_cast<std::size_t>(i)]}});
  }
  return {{"trucks", trucks},
          {"welfare", ev.welfare},
          {"fuel_saving", ev.fuel_saving},
          {"cost", ev.cost},
          {"potential", ev.potential}};
}

void plans_text(const NetworkGame& game, const PlanProfile& profile, std::ostream& out) {
  const NetworkEvaluation ev = evaluate(game, profile);
  const RoadNetwork& net = game.instance().network;
  out << std::fixed;
  for (int i = 0; i < game.truck_count(); ++i) {
    const TruckPlan& plan = profile[static_cast<std::size_t>(i)];
    out << "  truck " << game.truck(i).id << ": leaves " << net.node_name(game.truck(i).origin) << " at "
        << std::setprecision(1) << game.slot_time(i, plan.origin_slot) << " s";
    for (std::size_t j = 0; j < plan.departures.size(); ++j) {
      const int node = net.edge(game.truck(i).route[static_cast<std::size_t>(game.waits_at(i)[j])]).from;
      out << ", " << net.node_name(node) << " at " << plan.departures[j] << " s";
    }
    out << std::setprecision(4) << "; u = " << ev.utilities[static_cast<std::size_t>(i)] << " $\n";
  }
  out << std::setprecision(4) << "  welfare " << ev.welfare << " $ = fuel saving " << ev.fuel_saving << " $ - cost "
      << ev.cost << " $, potential " << ev.potential << " $\n";
}

}  // namespace

nlohmann::ordered_json network_solution(const NetworkGame& game, const std::string& solver, double max_profiles,
                                        const std::string& where, std::string* text_out) {
  Json doc;
  doc["format"] = "platoon-network-solution/1";
  doc["instance"] = game.instance().name;
  doc["solver"] = solver;
  std::ostringstream text;
  text << "instance " << game.instance().name << ": " << game.truck_count() << " trucks, "
       << game.instance().network.node_count() << " nodes, " << game.instance().network.edge_count() << " edges\n";
  if (solver == "best-response") {
    const NetworkDynamics dynamics = network_sweep_dynamics(game);
    doc["status"] = dynamics.converged ? "equilibrium" : "limit-reached";
    const Json figures = plans_json(game, dynamics.profile);
    for (const auto& [key, value] : figures.items()) doc[key] = value;
    doc["stats"] = {{"rounds", dynamics.rounds}, {"moves", dynamics.moves}};
    text << "Algorithm 1: " << (dynamics.converged ? "an NE" : "stopped") << " after " << dynamics.rounds << " rounds, "
         << dynamics.moves << " moves\n";
    plans_text(game, dynamics.profile, text);
  } else if (solver == "enumerate") {
    const NetworkEquilibria all = network_equilibria_by_brute_force(game, max_profiles);
    if (!all.complete) {
      std::ostringstream why;
      why << "has " << std::setprecision(3) << all.profiles << " plan profiles, more than the " << std::setprecision(0)
          << std::fixed << max_profiles << " (max-profiles) that the brute force tries";
      throw InvalidInput(where, why.str());
    }
    doc["status"] = "optimal";
    doc["profiles"] = all.profiles;
    doc["equilibrium_count"] = all.equilibria.size();
    Json list = Json::array();
    for (const PlanProfile& p : all.equilibria) list.push_back(plans_json(game, p));
    doc["equilibria"] = std::move(list);
    doc["social_optimum"] = all.optimum_welfare;
    doc["max_potential"] = all.max_potential;
    doc["price_of_anarchy"] = all.price_of_anarchy ? Json(*all.price_of_anarchy) : Json(nullptr);
    doc["price_of_stability"] = all.price_of_stability ? Json(*all.price_of_stability) : Json(nullptr);
    text << all.equilibria.size() << " pure NE among " << std::setprecision(0) << std::fixed << all.profiles
         << " plan profiles\n"
         << std::setprecision(4) << "W* " << all.optimum_welfare << " $, max potential " << all.max_potential << " $";
    if (all.price_of_anarchy) text << ", PoA " << *all.price_of_anarchy;
    if (all.price_of_stability) text << ", PoS " << *all.price_of_stability;
    text << "\n";
    for (std::size_t k = 0; k < all.equilibria.size(); ++k) {
      text << "NE " << k + 1 << ":\n";
      plans_text(game, all.equilibria[k], text);
    }
  } else {
    throw InvalidInput("solver", "unknown network solver \"" + solver + "\" (expected best-response or enumerate)");
  }
  if (text_out != nullptr) *text_out = text.str();
  return doc;
}

int run_network(const NetworkArgs& args, std::ostream& out) {
  const NetworkGame game(load_network_instance(args.file));
  std::string text;
  const Json doc = network_solution(game, args.solver, args.max_profiles, args.file, &text);
  out << (args.format == "text" ? text : doc.dump(2) + "\n");
  return 0;
}

int run_network_generate(const CorridorOptions& options, std::ostream& out) {
  out << network_instance_to_json(generate_corridor(options));
  return 0;
}

}  // namespace platoon::cli
