#include "model/network_instance.hpp"

#include <algorithm>
#include <unordered_map>

#include "model/errors.hpp"
#include "model/json_reader.hpp"
#include "model/number_text.hpp"

namespace platoon {
namespace {

using json = nlohmann::json;

/// A node named at `path` of `value`, which must exist.
int node_at(const RoadNetwork& net, const json& value, const std::string& path) {
  const std::string name = json_string(value, path);
  const std::optional<int> node = net.find_node(name);
  if (!node) throw InvalidInput(path, "unknown node \"" + name + "\"");
  return *node;
}

RoadNetwork read_network(ObjectReader& top) {
  ObjectReader n(top.required("network"), "network");
  RoadNetwork net;
  const json& nodes = json_array(n.required("nodes"), "network.nodes");
  if (nodes.size() < 2) throw InvalidInput("network.nodes", "needs at least two nodes");
  for (std::size_t k = 0; k < nodes.size(); ++k) {
    ObjectReader node(nodes[k], json_path("network.nodes", k));
    const std::string id = node.required_string("id");
    const bool hub = node.optional_bool("hub", false);
    node.finish();
    net.add_node(id, hub, node.path_of("id"));
  }
  const json& edges = json_array(n.required("edges"), "network.edges");
  if (edges.empty()) throw InvalidInput("network.edges", "needs at least one edge");
  for (std::size_t k = 0; k < edges.size(); ++k) {
    ObjectReader edge(edges[k], json_path("network.edges", k));
    const std::string from = edge.required_string("from");
    const std::string to = edge.required_string("to");
    const double length = edge.required_number("length");
    const double travel_time = edge.required_number("travel_time");
    edge.finish();
    net.add_edge(from, to, length, travel_time, edge.path());
  }
  n.finish();
  return net;
}

std::vector<NetworkTruck> read_trucks(ObjectReader& top, const RoadNetwork& net) {
  const json& list = read_truck_list(top, "trucks", "truck");
  std::vector<NetworkTruck> trucks;
  std::unordered_map<std::string, std::size_t> seen;
  for (std::size_t k = 0; k < list.size(); ++k) {
    ObjectReader t(list[k], json_path("trucks", k));
    NetworkTruck out;
    out.id = read_unique_id(t, "trucks", k, seen);
    out.origin = node_at(net, t.required("origin"), t.path_of("origin"));
    out.destination = node_at(net, t.required("destination"), t.path_of("destination"));
    if (out.origin == out.destination) throw InvalidInput(t.path_of("destination"), "is the truck's origin");
    if (const json* route = t.optional("route")) {
      const json& nodes = json_array(*route, t.path_of("route"));
      std::vector<int> through;
      for (std::size_t j = 0; j < nodes.size(); ++j)
        through.push_back(node_at(net, nodes[j], json_path(t.path_of("route"), j)));
      if (through.empty() || through.front() != out.origin || through.back() != out.destination)
        throw InvalidInput(t.path_of("route"), "must run from the truck's origin to its destination");
      out.route = net.route_through(through, t.path_of("route"));
    } else {
      out.route = net.shortest_route(out.origin, out.destination, t.path());
    }
    read_preferred_window(t, out.preferred, out.earliest, out.latest);
    out.max_wait = t.optional_number("max_wait", 0.0, 0.0);
    out.fleet = t.optional_string("fleet", "");
    t.finish();
    trucks.push_back(std::move(out));
  }
  return trucks;
}

/// As check_magnitudes for the one-origin game: what a truck can save over its route and
/// pay (at an end of its window, having waited all it may) stays where doubles resolve
/// the tolerance.
void check_network_magnitudes(const NetworkInstance& instance) {
  double max_f = 0;
  for (std::size_t k = 1; k <= instance.trucks.size(); ++k)
    max_f = std::max(max_f, instance.saving->per_metre(static_cast<int>(k)));
  for (std::size_t i = 0; i < instance.trucks.size(); ++i) {
    const NetworkTruck& t = instance.trucks[i];
    double length = 0;
    for (int e : t.route) length += instance.network.edge(e).length;
    const double saving = max_f * length;
    const double cost =
        std::max(instance.deviation->cost(t.earliest, t.preferred), instance.deviation->cost(t.latest, t.preferred)) +
        instance.waiting_cost * t.max_wait;
    if (!(saving <= kMaxVehicleDollars) || !(cost <= kMaxVehicleDollars)) {
      throw InvalidInput(json_path("trucks", i),
                         "could save " + shortest_text(saving) + " $ or pay " + shortest_text(cost) +
                             " $, more than the bound of " + shortest_text(kMaxVehicleDollars) +
                             " $ per truck within which figures are exact to the 1e-9 tolerance");
    }
  }
}

}  // namespace

NetworkInstance parse_network_instance(const std::string& text, const std::string& default_name) {
  const json doc = parse_strict_json(text);
  ObjectReader top(doc, "");
  const std::string format = top.required_string("format");
  if (format != "platoon-network/1")
    throw InvalidInput("format", "expected \"platoon-network/1\", got \"" + format + "\"");
  NetworkInstance instance;
  instance.name = top.optional_string("name", default_name);
  instance.network = read_network(top);
  instance.saving = parse_saving_model(top.required("saving"), "saving");
  instance.deviation = parse_deviation_cost(top.required("deviation"), "deviation");
  if (const json* waiting = top.optional("waiting")) {
    ObjectReader w(*waiting, "waiting");
    instance.waiting_cost = w.required_number("cost", 0.0);
    w.finish();
  }
  instance.trucks = read_trucks(top, instance.network);
  top.finish();
  check_network_magnitudes(instance);
  return instance;
}

NetworkInstance load_network_instance(const std::string& file) { return load_file_with(file, parse_network_instance); }

std::string network_instance_to_json(const NetworkInstance& instance) {
  nlohmann::ordered_json out;
  out["format"] = "platoon-network/1";
  out["name"] = instance.name;
  const RoadNetwork& net = instance.network;
  nlohmann::ordered_json nodes = nlohmann::ordered_json::array();
  for (int v = 0; v < net.node_count(); ++v) nodes.push_back({{"id", net.node_name(v)}, {"hub", net.is_hub(v)}});
  nlohmann::ordered_json edges = nlohmann::ordered_json::array();
  for (int e = 0; e < net.edge_count(); ++e) {
    const NetworkEdge& edge = net.edge(e);
    edges.push_back({{"from", net.node_name(edge.from)},
                     {"to", net.node_name(edge.to)},
                     {"length", edge.length},
                     {"travel_time", edge.travel_time}});
  }
  out["network"] = {{"nodes", nodes}, {"edges", edges}};
  out["saving"] = instance.saving->to_json();
  out["deviation"] = instance.deviation->to_json();
  out["waiting"] = {{"cost", instance.waiting_cost}};
  nlohmann::ordered_json trucks = nlohmann::ordered_json::array();
  for (const NetworkTruck& t : instance.trucks) {
    nlohmann::ordered_json route = nlohmann::ordered_json::array();
    route.push_back(net.node_name(t.origin));
    for (int e : t.route) route.push_back(net.node_name(net.edge(e).to));
    nlohmann::ordered_json truck = {{"id", t.id},
                                    {"origin", net.node_name(t.origin)},
                                    {"destination", net.node_name(t.destination)},
                                    {"route", route},
                                    {"preferred", t.preferred},
                                    {"window", {t.earliest, t.latest}},
                                    {"max_wait", t.max_wait}};
    if (!t.fleet.empty()) truck["fleet"] = t.fleet;
    trucks.push_back(std::move(truck));
  }
  out["trucks"] = std::move(trucks);
  return out.dump(2) + "\n";
}

}  // namespace platoon
