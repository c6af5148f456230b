// The study config (`platoon-study/1`): reading it strictly and writing it back.
#include <algorithm>
#include <cmath>
#include <set>

#include "model/errors.hpp"
#include "model/instance.hpp"
#include "model/json_reader.hpp"
#include "solvers/report_format.hpp"
#include "study/comparisons.hpp"
#include "study/study.hpp"

namespace platoon {
namespace {

/// A JSON value as the option's type: booleans, whole numbers, numbers and strings.
OptionValue option_from_json(const SolverEntry& solver, const std::string& key, const nlohmann::json& value,
                             const std::string& path) {
  try {
    (void)solver.require_option(key);
  } catch (const InvalidInput& e) {
    throw InvalidInput(path, e.reason());
  }
  if (value.is_boolean()) return value.get<bool>();
  if (value.is_number_integer()) return static_cast<std::int64_t>(value.get<long long>());
  if (value.is_number()) return json_number(value, path);
  if (value.is_string()) return value.get<std::string>();
  throw InvalidInput(path, "must be a boolean, a number or a string");
}

/// One entry of `solvers`: a name, or {"solver": name, "label": ..., "options": {...}}.
StudySolver read_study_solver(const nlohmann::json& item, const std::string& path) {
  StudySolver out;
  if (item.is_string()) {
    out.solver = &require_solver(item.get<std::string>(), path);
    out.label = out.solver->name;
    return out;
  }
  ObjectReader entry(item, path);
  out.solver = &require_solver(entry.required_string("solver"), entry.path_of("solver"));
  out.label = entry.optional_string("label", out.solver->name);
  if (out.label.empty() || out.label.find_first_of(",\n\"") != std::string::npos) {
    throw InvalidInput(entry.path_of("label"), "must be non-empty, without commas, quotes or line breaks");
  }
  if (const auto* options = entry.optional("options")) {
    ObjectReader table(*options, entry.path_of("options"));
    for (auto it = options->begin(); it != options->end(); ++it) {
      const std::string at = table.path_of(it.key());
      out.values.set(it.key(), option_from_json(*out.solver, it.key(), it.value(), at));
      (void)table.required(it.key());
    }
    table.finish();
  }
  // Checked now, so that a bad option stops the study before anything is solved.
  try {
    (void)out.solver->resolve(out.values);
  } catch (const InvalidInput& e) {
    throw InvalidInput(entry.path_of("options") + "." + e.path(), e.reason());
  }
  entry.finish();
  return out;
}

std::vector<double> read_alphas(const nlohmann::json& v) {
  std::vector<double> alphas;
  if (v.is_object()) {
    ObjectReader range(v, "alphas");
    const double from = range.required_number("from", 0);
    const double to = range.required_number("to", from);
    const double step = range.required_number("step", 1e-9);
    range.finish();
    if ((to - from) / step > 1e6) throw InvalidInput("alphas", "more than a million values");
    for (double a = from; a <= to + 1e-9 * step; a += step) alphas.push_back(a);
  } else {
    for (std::size_t k = 0; k < json_array(v, "alphas").size(); ++k)
      alphas.push_back(json_number(v[k], json_path("alphas", k), 0));
  }
  if (alphas.empty()) throw InvalidInput("alphas", "needs at least one value");
  return alphas;
}

std::vector<int> read_vehicle_counts(const nlohmann::json& v) {
  std::vector<int> counts;
  for (std::size_t k = 0; k < json_array(v, "vehicles").size(); ++k) {
    const double n = json_number(v[k], json_path("vehicles", k), 1);
    if (n != std::floor(n) || n > 5'000'000)
      throw InvalidInput(json_path("vehicles", k), "must be a whole number in [1, 5000000]");
    counts.push_back(static_cast<int>(n));
  }
  if (counts.empty()) throw InvalidInput("vehicles", "needs at least one count");
  return counts;
}

/// A half-width or a list of distinct ones, each at least 0 s.
std::vector<double> read_windows(const nlohmann::json& v) {
  if (v.is_number()) return {json_number(v, "window", 0)};
  std::vector<double> widths;
  for (std::size_t k = 0; k < json_array(v, "window").size(); ++k) {
    const double w = json_number(v[k], json_path("window", k), 0);
    if (std::find(widths.begin(), widths.end(), w) != widths.end())
      throw InvalidInput(json_path("window", k), format_number(w) + " appears twice");
    widths.push_back(w);
  }
  if (widths.empty()) throw InvalidInput("window", "needs at least one half-width");
  return widths;
}

std::vector<StudySolver> read_study_solvers(const nlohmann::json& v) {
  std::vector<StudySolver> solvers;
  std::set<std::string> labels;
  for (std::size_t k = 0; k < json_array(v, "solvers").size(); ++k) {
    solvers.push_back(read_study_solver(v[k], json_path("solvers", k)));
    if (!labels.insert(solvers.back().label).second) {
      throw InvalidInput(
          json_path("solvers", k),
          "label \"" + solvers.back().label + "\" appears twice (give each run of one solver its own \"label\")");
    }
  }
  if (solvers.empty()) throw InvalidInput("solvers", "needs at least one solver");
  return solvers;
}

void read_limits(const nlohmann::json& v, Limits& limits) {
  ObjectReader reader(v, "limits");
  limits.time_seconds = reader.optional_number("time_seconds", limits.time_seconds, 0);
  limits.nodes = reader.optional_integer("nodes", 0, 0, std::int64_t{1} << 62);
  limits.memory_bytes = static_cast<std::size_t>(reader.optional_number("memory_mib", 4096, 1) * 1024 * 1024);
  reader.finish();
}

/// `fleets`: {"counts": [k...], "split": "uniform" | "destination"} or {"shares": [...]}.
void read_fleets(const nlohmann::json& v, StudyConfig& c) {
  ObjectReader reader(v, "fleets");
  if (const auto* shares = reader.optional("shares")) {
    if (reader.has("counts") || reader.has("split")) {
      throw InvalidInput("fleets.shares", "gives the owners itself: no \"counts\" or \"split\" beside it");
    }
    double total = 0;
    for (std::size_t k = 0; k < json_array(*shares, "fleets.shares").size(); ++k) {
      const double share = json_number((*shares)[k], json_path("fleets.shares", k), 0);
      c.fleet_shares.push_back(share);
      total += share;
    }
    if (c.fleet_shares.size() < 1 || !(total > 0)) throw InvalidInput("fleets.shares", "needs a positive share");
    c.fleet_split = "shares";
    c.fleets = {static_cast<int>(c.fleet_shares.size())};
  } else {
    const nlohmann::json& counts = reader.required("counts");
    for (std::size_t k = 0; k < json_array(counts, "fleets.counts").size(); ++k) {
      const double n = json_number(counts[k], json_path("fleets.counts", k), 1);
      if (n != std::floor(n) || n > 1e6)
        throw InvalidInput(json_path("fleets.counts", k), "must be a whole number in [1, 1000000]");
      c.fleets.push_back(static_cast<int>(n));
    }
    if (c.fleets.empty()) throw InvalidInput("fleets.counts", "needs at least one count");
    c.fleet_split = reader.optional_string("split", "uniform");
    if (c.fleet_split != "uniform" && c.fleet_split != "destination") {
      throw InvalidInput("fleets.split", "expected \"uniform\" or \"destination\", got \"" + c.fleet_split + "\"");
    }
  }
  reader.finish();
}

bool has_label(const StudyConfig& c, const std::string& label) {
  return std::any_of(c.solvers.begin(), c.solvers.end(), [&](const StudySolver& s) { return s.label == label; });
}

/// `reference`: a label of the study, or a solver that proves W*, which the study then runs too.
void read_reference(const nlohmann::json& v, StudyConfig& c) {
  if (!v.is_string()) throw InvalidInput("reference", "expected a solver label (a string)");
  c.reference = v.get<std::string>();
  const auto labelled =
      std::find_if(c.solvers.begin(), c.solvers.end(), [&](const StudySolver& s) { return s.label == c.reference; });
  const SolverEntry& solver =
      labelled != c.solvers.end() ? *labelled->solver : require_solver(c.reference, "reference");
  if (!proves_social_optimum(solver)) {
    throw InvalidInput("reference", "\"" + c.reference +
                                        "\" does not prove W*; name a label of the study or a solver that does "
                                        "(optimum, enumerate)");
  }
  if (labelled == c.solvers.end()) c.solvers.push_back({c.reference, &solver, {}});
}

[[noreturn]] void refuse_label(const StudyConfig& c, const std::string& at, const std::string& label) {
  std::string labels;
  for (const StudySolver& s : c.solvers) labels.append(labels.empty() ? "" : ", ").append(s.label);
  throw InvalidInput(at, "\"" + label + "\" is not a solver label of the study (" + labels + ")");
}

[[noreturn]] void refuse_self_pair(const std::string& at, const std::string& label) {
  throw InvalidInput(at, "compares \"" + label + "\" with itself");
}

/// `compare`: [["A", "B"], ...], labels of the study's solvers.
void read_compare(const nlohmann::json& v, StudyConfig& c) {
  const nlohmann::json& pairs = json_array(v, "compare");
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    const std::string at = json_path("compare", k);
    if (!pairs[k].is_array() || pairs[k].size() != 2 || !pairs[k][0].is_string() || !pairs[k][1].is_string()) {
      throw InvalidInput(at, "expected a pair of solver labels, e.g. [\"logit\", \"potential-max\"]");
    }
    const std::string a = pairs[k][0].get<std::string>(), b = pairs[k][1].get<std::string>();
    if (!has_label(c, a)) refuse_label(c, at, a);
    if (!has_label(c, b)) refuse_label(c, at, b);
    if (a == b) refuse_self_pair(at, a);
    c.compare.emplace_back(a, b);
  }
}

}  // namespace

StudyConfig::StudyConfig()
    : saving(std::make_shared<FollowerSaving>(5e-5)), deviation(std::make_shared<LinearDeviation>(1.5e-2)) {
  for (int a = 0; a <= 1500; a += 100) alphas.push_back(a);
  for (const char* name : {"best-response", "cooperative-local", "enumerate", "potential-max", "optimum"}) {
    solvers.push_back({name, &require_solver(name, "solvers"), {}});
  }
  limits.time_seconds = 60;
}

StudyConfig parse_study_config(const std::string& text) {
  const nlohmann::json doc = parse_strict_json(text);
  ObjectReader top(doc, "");
  StudyConfig c;
  const std::string format = top.required_string("format");
  if (format != "platoon-study/1") throw InvalidInput("format", "expected \"platoon-study/1\", got \"" + format + "\"");
  c.name = top.optional_string("name", c.name);
  c.network = top.optional_string("network", c.network);
  if (c.network != "paper" && c.network != "random") throw InvalidInput("network", "expected \"paper\" or \"random\"");
  if (c.network == "paper" && top.has("nodes")) {
    throw InvalidInput("nodes", "applies to \"network\": \"random\" only (the paper's network has 13 nodes)");
  }
  c.nodes = static_cast<int>(top.optional_integer("nodes", c.nodes, 2, 10'000'000));
  if (const auto* v = top.optional("vehicles")) c.vehicles = read_vehicle_counts(*v);
  if (const auto* v = top.optional("alphas")) c.alphas = read_alphas(*v);
  c.first_seed = static_cast<std::uint64_t>(top.optional_integer("first_seed", 1, 0, std::int64_t{1} << 53));
  c.seeds = static_cast<int>(top.optional_integer("seeds", c.seeds, 1, 10'000'000));
  if (const auto* v = top.optional("window")) c.windows = read_windows(*v);
  if (c.windows.size() > 1 && top.has("fleets")) {
    throw InvalidInput("window", "takes one width in a study with \"fleets\" (their rows pool by owners)");
  }
  if (const auto* v = top.optional("fleets")) read_fleets(*v, c);
  // The same readers as the instance files', so the models mean the same in both.
  if (const auto* v = top.optional("saving")) c.saving = parse_saving_model(*v, "saving");
  if (const auto* v = top.optional("deviation")) c.deviation = parse_deviation_cost(*v, "deviation");
  if (const auto* v = top.optional("solvers")) c.solvers = read_study_solvers(*v);
  if (const auto* v = top.optional("reference")) read_reference(*v, c);
  if (const auto* v = top.optional("compare")) read_compare(*v, c);
  if (const auto* v = top.optional("limits")) read_limits(*v, c.limits);
  if (const auto* v = top.optional("example")) {
    ObjectReader ex(*v, "example");
    c.example_vehicles = static_cast<int>(ex.optional_integer("vehicles", c.example_vehicles, 0, 1000));
    c.example_alpha = ex.optional_number("alpha", c.example_alpha, 0);
    c.example_seed = static_cast<std::uint64_t>(ex.optional_integer("seed", 1854, 0, std::int64_t{1} << 53));
    ex.finish();
  } else {
    // The evolution figure of a study of one's own shows one of its own draws (the paper's
    // 5-truck example is the paper's study's, where no config is given): its smallest N
    // (at most 12 trucks, so the figure stays readable), its largest alpha, its first seed.
    c.example_vehicles = std::min(12, *std::min_element(c.vehicles.begin(), c.vehicles.end()));
    c.example_alpha = *std::max_element(c.alphas.begin(), c.alphas.end());
    c.example_seed = c.first_seed;
  }
  c.instances_dir = top.optional_string("instances", "");
  if (!c.instances_dir.empty() && !c.fleets.empty()) {
    throw InvalidInput("fleets", "applies to generated instances; instance files carry their trucks' own \"fleet\"");
  }
  c.skip_bad_files = top.optional_bool("skip_bad_files", false);
  c.force = top.optional_bool("force", false);
  top.finish();
  return c;
}

nlohmann::ordered_json study_config_to_json(const StudyConfig& c) {
  nlohmann::ordered_json j;
  j["format"] = "platoon-study/1";
  j["name"] = c.name;
  // A study of instance files: what generates instances does not apply to it.
  const bool files = !c.instances_dir.empty();
  if (files) {
    j["instances"] = c.instances_dir;
    j["skip_bad_files"] = c.skip_bad_files;
  }
  if (!files) {
    j["network"] = c.network;
    if (c.network == "random") j["nodes"] = c.nodes;
    j["vehicles"] = c.vehicles;
    j["alphas"] = c.alphas;
    j["first_seed"] = c.first_seed;
    j["seeds"] = c.seeds;
    // One width as a number, as configs before lists were allowed read (and fingerprint).
    if (c.windows.size() == 1) {
      j["window"] = c.windows.front();
    } else {
      j["window"] = c.windows;
    }
    if (c.fleet_split == "shares") {
      j["fleets"] = {{"shares", c.fleet_shares}};
    } else if (!c.fleets.empty()) {
      j["fleets"] = {{"counts", c.fleets}, {"split", c.fleet_split}};
    }
    j["saving"] = c.saving->to_json();
    j["deviation"] = c.deviation->to_json();
  }
  nlohmann::ordered_json solvers = nlohmann::ordered_json::array();
  for (const StudySolver& s : c.solvers) {
    nlohmann::ordered_json options = nlohmann::ordered_json::object();
    for (const auto& entry : s.values.all()) {
      std::visit([&](const auto& v) { options[entry.first] = v; }, entry.second);
    }
    solvers.push_back({{"solver", s.solver->name}, {"label", s.label}, {"options", std::move(options)}});
  }
  j["solvers"] = std::move(solvers);
  // Written only when given, so the configs of earlier studies read back to the same bytes.
  if (!c.reference.empty()) j["reference"] = c.reference;
  if (!c.compare.empty()) {
    nlohmann::ordered_json pairs = nlohmann::ordered_json::array();
    for (const auto& [a, b] : c.compare) pairs.push_back({a, b});
    j["compare"] = std::move(pairs);
  }
  j["limits"] = {{"time_seconds", c.limits.time_seconds},
                 {"nodes", c.limits.nodes},
                 {"memory_mib", static_cast<double>(c.limits.memory_bytes) / (1024.0 * 1024.0)}};
  if (!files) j["example"] = {{"vehicles", c.example_vehicles}, {"alpha", c.example_alpha}, {"seed", c.example_seed}};
  j["force"] = c.force;
  return j;
}

}  // namespace platoon
