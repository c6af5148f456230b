#include "model/instance.hpp"

#include <algorithm>
#include <filesystem>
#include <sstream>
#include <unordered_map>

#include "model/errors.hpp"
#include "model/json_reader.hpp"
#include "model/number_text.hpp"

namespace platoon {
namespace {

using nlohmann::json;

std::string number_text(double x) { return shortest_text(x); }

}  // namespace

RoadTree parse_network(const nlohmann::json& value) {
  ObjectReader net(value, "network");
  const std::string origin = net.required_string("origin");
  const json& edges = json_array(net.required("edges"), "network.edges");
  std::vector<RoadSegment> segments;
  segments.reserve(edges.size());
  for (std::size_t k = 0; k < edges.size(); ++k) {
    ObjectReader e(edges[k], json_path("network.edges", k));
    RoadSegment seg;
    seg.from = e.required_string("from");
    seg.to = e.required_string("to");
    seg.length = json_number(e.required("length"), e.path_of("length"));
    e.finish();
    segments.push_back(std::move(seg));
  }
  net.finish();
  if (segments.empty()) throw InvalidInput("network.edges", "needs at least one edge");
  return RoadTree::build(origin, segments, "network");
}

namespace {

RoadTree read_network(ObjectReader& top) { return parse_network(top.required("network")); }

}  // namespace

std::shared_ptr<const SavingModel> parse_saving_model(const nlohmann::json& value, const std::string& path) {
  ObjectReader s(value, path);
  const std::string model = s.required_string("model");
  std::shared_ptr<const SavingModel> out;
  if (model == "follower") {
    out = std::make_shared<FollowerSaving>(s.required_number("kp", 0.0));
  } else if (model == "table") {
    const json& values = json_array(s.required("values"), s.path_of("values"));
    if (values.empty()) throw InvalidInput(s.path_of("values"), "needs at least one value");
    std::vector<double> f;
    for (std::size_t k = 0; k < values.size(); ++k)
      f.push_back(json_number(values[k], json_path(s.path_of("values"), k), 0.0));
    out = std::make_shared<TableSaving>(std::move(f));
  } else {
    throw InvalidInput(s.path_of("model"), "unknown model \"" + model + "\" (expected follower or table)");
  }
  s.finish();
  return out;
}

std::shared_ptr<const DeviationCost> parse_deviation_cost(const nlohmann::json& value, const std::string& path) {
  ObjectReader d(value, path);
  const std::string model = d.required_string("model");
  std::shared_ptr<const DeviationCost> out;
  if (model == "linear") {
    out = std::make_shared<LinearDeviation>(d.required_number("kt", 0.0));
  } else if (model == "asymmetric") {
    const double early = d.required_number("early", 0.0);
    const double late = d.required_number("late", 0.0);
    out = std::make_shared<AsymmetricDeviation>(early, late);
  } else {
    throw InvalidInput(d.path_of("model"), "unknown model \"" + model + "\" (expected linear or asymmetric)");
  }
  d.finish();
  return out;
}

namespace {

std::vector<Vehicle> read_vehicles(ObjectReader& top, const RoadTree& network) {
  const json& list = read_truck_list(top, "vehicles", "vehicle");
  std::vector<Vehicle> vehicles;
  vehicles.reserve(list.size());
  std::unordered_map<std::string, std::size_t> seen;
  for (std::size_t k = 0; k < list.size(); ++k) {
    ObjectReader v(list[k], json_path("vehicles", k));
    Vehicle out;
    out.id = read_unique_id(v, "vehicles", k, seen);
    const std::string destination = v.required_string("destination");
    out.destination = network.find_node(destination);
    if (out.destination < 0) throw InvalidInput(v.path_of("destination"), "unknown node \"" + destination + "\"");
    if (out.destination == network.root()) {
      throw InvalidInput(v.path_of("destination"), "is the origin \"" + destination + "\"");
    }
    read_preferred_window(v, out.preferred, out.earliest, out.latest);
    out.fleet = v.optional_string("fleet", "");
    v.finish();
    vehicles.push_back(std::move(out));
  }
  return vehicles;
}

}  // namespace

Instance parse_instance(const std::string& text, const std::string& default_name) {
  const json doc = parse_strict_json(text);
  ObjectReader top(doc, "");
  const std::string format = top.required_string("format");
  if (format != "platoon-instance/1") {
    throw InvalidInput("format", "expected \"platoon-instance/1\", got \"" + format + "\"");
  }
  Instance instance;
  instance.name = top.optional_string("name", default_name);
  instance.network = read_network(top);
  instance.saving = parse_saving_model(top.required("saving"), "saving");
  instance.deviation = parse_deviation_cost(top.required("deviation"), "deviation");
  instance.vehicles = read_vehicles(top, instance.network);
  top.finish();
  check_magnitudes(instance);
  return instance;
}

void check_magnitudes(const Instance& instance) {
  const std::size_t n = instance.vehicles.size();
  double max_f = 0;
  for (std::size_t k = 1; k <= n; ++k) max_f = std::max(max_f, instance.saving->per_metre(static_cast<int>(k)));
  const std::string saving_key =
      instance.saving->name() == "follower" ? std::string("saving.kp") : std::string("saving.values");
  const std::string deviation_key =
      instance.deviation->name() == "linear" ? std::string("deviation.kt") : std::string("deviation");
  for (std::size_t k = 0; k < n; ++k) {
    const Vehicle& v = instance.vehicles[k];
    const double length = instance.network.path_length(v.destination);
    const double saving = max_f * length;
    if (!(saving <= kMaxVehicleDollars)) {
      throw InvalidInput(saving_key, "vehicle \"" + v.id + "\" could save " + number_text(saving) + " $ over its " +
                                         number_text(length) + " m, more than the bound of " +
                                         number_text(kMaxVehicleDollars) +
                                         " $ per vehicle within which figures are exact to the 1e-9 tolerance");
    }
    const double cost =
        std::max(instance.deviation->cost(v.earliest, v.preferred), instance.deviation->cost(v.latest, v.preferred));
    if (!(cost <= kMaxVehicleDollars)) {
      throw InvalidInput(deviation_key, "vehicle \"" + v.id + "\" could pay " + number_text(cost) +
                                            " $ at an end of its window, more than the bound of " +
                                            number_text(kMaxVehicleDollars) +
                                            " $ per vehicle within which figures are exact to the 1e-9 tolerance");
    }
  }
}

const json& read_truck_list(ObjectReader& top, const std::string& key, const std::string& noun) {
  const json& list = json_array(top.required(key), key);
  if (list.empty()) throw InvalidInput(key, "needs at least one " + noun);
  if (list.size() > kMaxVehicles) {
    throw InvalidInput(key, "has " + std::to_string(list.size()) + " " + noun + "s, more than the limit of " +
                                std::to_string(kMaxVehicles));
  }
  return list;
}

std::string read_unique_id(ObjectReader& entry, const std::string& key, std::size_t k,
                           std::unordered_map<std::string, std::size_t>& seen) {
  std::string id = entry.required_string("id");
  if (id.empty()) throw InvalidInput(entry.path_of("id"), "must be a non-empty string");
  if (auto [it, fresh] = seen.emplace(id, k); !fresh) {
    throw InvalidInput(entry.path_of("id"), "duplicate id \"" + id + "\" (also " + json_path(key, it->second) + ")");
  }
  return id;
}

void read_preferred_window(ObjectReader& entry, double& preferred, double& earliest, double& latest) {
  preferred = entry.required_number("preferred");
  const std::string at = entry.path_of("window");
  const json& window = json_array(entry.required("window"), at);
  if (window.size() != 2) throw InvalidInput(at, "must be [earliest, latest]");
  earliest = json_number(window[0], json_path(at, 0));
  latest = json_number(window[1], json_path(at, 1));
  if (earliest > latest) {
    throw InvalidInput(at, "earliest " + number_text(earliest) + " is after latest " + number_text(latest));
  }
  if (preferred < earliest || preferred > latest) {
    throw InvalidInput(at, "preferred " + number_text(preferred) + " lies outside [" + number_text(earliest) + ", " +
                               number_text(latest) + "]");
  }
}

std::string read_instance_text(const std::string& file) { return read_text_file(file, kMaxInstanceBytes); }

std::string default_instance_name(const std::string& file) {
  return file == "-" ? std::string("stdin") : std::filesystem::path(file).stem().string();
}

InvalidInput error_in_file(const std::string& file, const InvalidInput& e) {
  return InvalidInput(file + ": " + (e.path().empty() ? "(top)" : e.path()), e.reason());
}

Instance load_instance(const std::string& file) { return load_file_with(file, parse_instance); }

std::string instance_to_json(const Instance& instance) {
  nlohmann::ordered_json out;
  out["format"] = "platoon-instance/1";
  out["name"] = instance.name;
  const RoadTree& net = instance.network;
  nlohmann::ordered_json edges = nlohmann::ordered_json::array();
  for (int e = 0; e < net.edge_count(); ++e) {
    const RoadSegment& seg = net.segment(e);
    edges.push_back({{"from", seg.from}, {"to", seg.to}, {"length", seg.length}});
  }
  out["network"] = {{"origin", net.node_name(net.root())}, {"edges", std::move(edges)}};
  out["saving"] = instance.saving->to_json();
  out["deviation"] = instance.deviation->to_json();
  nlohmann::ordered_json vehicles = nlohmann::ordered_json::array();
  for (const Vehicle& v : instance.vehicles) {
    nlohmann::ordered_json item = {{"id", v.id},
                                   {"destination", net.node_name(v.destination)},
                                   {"preferred", v.preferred},
                                   {"window", {v.earliest, v.latest}}};
    if (!v.fleet.empty()) item["fleet"] = v.fleet;
    vehicles.push_back(std::move(item));
  }
  out["vehicles"] = std::move(vehicles);
  return out.dump(2) + "\n";
}

}  // namespace platoon
