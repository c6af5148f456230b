#include "study/study.hpp"

#include <sched.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <sstream>
#include <thread>

#include "model/errors.hpp"
#include "model/evaluation.hpp"
#include "model/game_state.hpp"
#include "model/generator.hpp"
#include "model/json_reader.hpp"
#include "model/subgames.hpp"
#include "solvers/registry.hpp"
#include "solvers/report_format.hpp"
#include "study/comparisons.hpp"
#include "study/ranks.hpp"

namespace platoon {
namespace fs = std::filesystem;
namespace {

constexpr double kMaxEstimatedRows = 5e6;

std::string number(double x) { return format_number(x); }

/// The columns every row has, before the solvers' own and after them.
const std::vector<std::string> kFrontColumns = {"instance",
                                                "N",
                                                "alpha",
                                                "seed",
                                                "group",
                                                "solver",
                                                "status",
                                                "stopped_by",
                                                "welfare",
                                                "fuel_saving",
                                                "deviation_cost",
                                                "potential",
                                                "non_platooning_share",
                                                "platoons",
                                                "bound",
                                                "is_equilibrium"};
const std::vector<std::string> kBackColumns = {"seconds",    "rounds",      "moves",  "nodes",
                                               "departures", "fingerprint", "program"};

/// FNV-1a, 64 bits, as 16 hex digits: a fingerprint, not a security measure.
std::string hash_hex(const std::string& text, std::uint64_t h = 14695981039346656037ULL) {
  for (unsigned char c : text) h = (h ^ c) * 1099511628211ULL;
  char buffer[17];
  std::snprintf(buffer, sizeof buffer, "%016llx", static_cast<unsigned long long>(h));
  return buffer;
}

/// The group of an instance file in the summaries: its name without a trailing seed
/// ("-s7" or "-7"), so the files of one set-up drawn with different seeds pool together
/// and files of different set-ups do not.
std::string file_group(const std::string& name) {
  std::size_t end = name.size();
  while (end > 0 && std::isdigit(static_cast<unsigned char>(name[end - 1]))) --end;
  if (end == name.size() || end == 0) return name;
  if (name[end - 1] == 's' && end >= 2 && name[end - 2] == '-') return name.substr(0, end - 2);
  if (name[end - 1] == '-') return name.substr(0, end - 1);
  return name;
}

/// What a row's figures depend on besides the program: the instance's content and the
/// solver with its resolved options and the limits.
std::string row_fingerprint(const StudyConfig& c, const Instance& instance, const StudySolver& solver) {
  std::string spec = instance_to_json(instance);
  spec += "\n" + solver.label + "\n" + solver.solver->name;
  const OptionValues resolved = solver.solver->resolve(solver.values);
  for (const auto& [key, value] : resolved.all()) spec += "\n" + key + "=" + to_string(value);
  spec += "\nlimits " + format_number(c.limits.time_seconds) + " " + std::to_string(c.limits.nodes) + " " +
          std::to_string(c.limits.memory_bytes);
  return hash_hex(spec);
}

/// One instance of the study: generated from (N, alpha, seed) or read from a file.
struct InstanceSpec {
  int vehicles = 0;
  double alpha = 0;
  std::uint64_t seed = 0;
  std::string file;
  int fleets = 0;       ///< owners given to the generated trucks (0: none)
  double window = 500;  ///< the generated trucks' half-width, s
};

Instance make_instance(const StudyConfig& c, const InstanceSpec& spec) {
  if (!spec.file.empty()) return load_instance(spec.file);
  GeneratorOptions o;
  o.network = c.network;
  o.nodes = c.nodes;
  o.vehicles = spec.vehicles;
  o.alpha = spec.alpha;
  o.window = spec.window;
  o.seed = spec.seed;
  Instance instance = generate_instance(o);
  if (c.windows.size() > 1) instance.name += "-w" + number(spec.window);
  instance.saving = c.saving;
  instance.deviation = c.deviation;
  if (spec.fleets > 0) assign_fleets(instance, spec.fleets, c.fleet_split, c.fleet_shares, spec.seed);
  check_magnitudes(instance);
  return instance;
}

/// Every file loaded before anything is solved: a bad one is refused with the others
/// (all named), or left out with a warning when the config says to skip them.
std::vector<InstanceSpec> checked_files(const StudyConfig& c, std::vector<InstanceSpec> files) {
  std::vector<InstanceSpec> good;
  std::vector<std::string> bad;
  for (InstanceSpec& spec : files) {
    try {
      (void)load_instance(spec.file);
      good.push_back(std::move(spec));
    } catch (const InvalidInput& e) {
      bad.push_back(e.what());
    }
  }
  if (bad.empty()) return good;
  std::string list;
  for (const std::string& b : bad) list += "\n  " + b;
  if (!c.skip_bad_files) {
    throw InvalidInput("--instances", std::to_string(bad.size()) + " of " + std::to_string(files.size()) +
                                          " files are not valid instances (nothing was solved; fix them, or pass "
                                          "--skip-bad-files to leave them out):" +
                                          list);
  }
  if (c.warnings != nullptr) {
    *c.warnings << "platoon study: left out " << bad.size() << " files that are not valid instances:" << list << "\n";
  }
  if (good.empty()) throw InvalidInput("--instances", "no valid instance files in " + c.instances_dir);
  return good;
}

std::vector<InstanceSpec> study_instances(const StudyConfig& c) {
  std::vector<InstanceSpec> out;
  if (!c.instances_dir.empty()) {
    if (!fs::is_directory(c.instances_dir)) throw InvalidInput("--instances", c.instances_dir + " is not a directory");
    for (const auto& entry : fs::directory_iterator(c.instances_dir)) {
      std::string extension = entry.path().extension().string();
      for (char& ch : extension) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
      if (entry.is_regular_file() && extension == ".json") out.push_back({0, 0, 0, entry.path().string(), 0});
    }
    std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.file < b.file; });
    if (out.empty()) throw InvalidInput("--instances", "no .json files in " + c.instances_dir);
    return checked_files(c, std::move(out));
  }
  for (int n : c.vehicles) {
    for (double window : c.windows) {
      for (double alpha : c.alphas) {
        for (int k = 0; k < c.seeds; ++k) {
          const std::uint64_t seed = c.first_seed + static_cast<std::uint64_t>(k);
          if (c.fleets.empty()) out.push_back({n, alpha, seed, "", 0, window});
          for (int owners : c.fleets) out.push_back({n, alpha, seed, "", owners, window});
        }
      }
    }
  }
  return out;
}

/// The canonical form of a config, stored beside the results to make resuming safe.
std::string config_fingerprint(const StudyConfig& c) { return study_config_to_json(c).dump(2) + "\n"; }

/// One finished row of runs.csv, without its line end, and how its solve ended.
struct Row {
  std::string line;
  Status status = Status::limit_reached;
  StopReason stop = StopReason::none;
  double seconds = 0;   ///< the solve's own time
  bool reused = false;  ///< kept from an earlier run, not solved by this one
  /// Every NE of the instance, from an enumeration that listed them all, for the ranks of
  /// the other rows' NE (comparison cells); null otherwise.
  std::shared_ptr<const EquilibriumList> equilibria;
};

Row solve_row(const StudyConfig& c, const std::vector<std::string>& columns, const InstanceSpec& spec, const Game& game,
              const StudySolver& solver, const std::atomic<bool>* cancel) {
  Options options;
  options.limits = c.limits;
  options.values = solver.values;
  Hooks hooks;
  hooks.cancel = cancel;
  const Result r = solver.solver->solve(game, options, hooks);
  const Evaluation ev = evaluate(game, r.profile);
  std::map<std::string, std::string> cells;
  // An instance file's rows are named by the file, which is what its user knows it by (the
  // `name` inside may be a generator's); the group still pools by that name.
  cells["instance"] = spec.file.empty() ? game.instance().name : fs::path(spec.file).filename().string();
  cells["N"] = std::to_string(game.vehicle_count());
  cells["alpha"] = spec.file.empty() ? number(spec.alpha) : "";
  cells["seed"] = spec.file.empty() ? std::to_string(spec.seed) : "";
  // Generated draws with owners pool by their number of owners, draws of several window
  // widths by their width.
  cells["group"] = !spec.file.empty()     ? file_group(game.instance().name)
                   : spec.fleets > 0      ? "fleets-" + std::to_string(spec.fleets)
                   : c.windows.size() > 1 ? "window-" + number(spec.window)
                                          : "";
  cells["solver"] = solver.label;
  cells["status"] = to_string(r.status);
  cells["stopped_by"] = to_string(r.stop);
  cells["welfare"] = number(ev.welfare);
  cells["fuel_saving"] = number(ev.fuel_saving);
  cells["deviation_cost"] = number(ev.deviation_cost);
  cells["potential"] = number(ev.potential);
  cells["non_platooning_share"] = number(ev.non_platooning_share);
  cells["platoons"] = std::to_string(ev.platoons.size());
  cells["bound"] = r.bound ? number(*r.bound) : "";
  cells["is_equilibrium"] = improvements(game, r.profile).empty() ? "true" : "false";
  if (r.report) {
    const std::vector<std::string> own = r.report->csv_cells(game);
    for (std::size_t k = 0; k < own.size() && k < solver.solver->csv_columns.size(); ++k) {
      cells[solver.solver->csv_columns[k]] = own[k];
    }
  }
  cells["seconds"] = number(r.stats.seconds);
  cells["rounds"] = std::to_string(r.stats.rounds);
  cells["moves"] = std::to_string(r.stats.moves);
  cells["nodes"] = std::to_string(r.stats.nodes);
  std::string departures;
  for (int i = 0; i < game.vehicle_count(); ++i) {
    departures += (i ? " " : "") + number(game.slot_time(r.profile[static_cast<std::size_t>(i)]));
  }
  cells["departures"] = departures;
  cells["fingerprint"] = row_fingerprint(c, game.instance(), solver);
  cells["program"] = program_version();
  Row row{{}, r.status, r.stop, r.stats.seconds, false, equilibrium_list(*solver.solver, r, game)};
  for (std::size_t k = 0; k < columns.size(); ++k) row.line += (k ? "," : "") + cells[columns[k]];
  return row;
}

std::string header_line(const std::vector<std::string>& columns) {
  std::string out;
  for (const std::string& c : columns) out += (out.empty() ? "" : ",") + c;
  return out;
}

}  // namespace

void write_evolution(const StudyConfig& c, const std::string& dir) {
  if (c.example_vehicles <= 0) return;
  // The study's own network and models, so the example is one of its instances.
  const Game game(make_instance(c, {c.example_vehicles, c.example_alpha, c.example_seed, "", 0, c.windows.front()}));
  Options options;
  options.trace = true;
  const Result r = require_solver("best-response", "example").solve(game, options, Hooks{});
  std::ostringstream out;
  out << "step,round,vehicle,departure,instance\n";
  Profile s = game.preferred_profile();
  auto dump = [&](std::size_t step, int round) {
    for (int i = 0; i < game.vehicle_count(); ++i) {
      out << step << "," << round << "," << game.vehicle(i).id << ","
          << number(game.slot_time(s[static_cast<std::size_t>(i)])) << "," << game.instance().name << "\n";
    }
  };
  dump(0, 0);
  for (std::size_t k = 0; k < r.trace.size(); ++k) {
    s[static_cast<std::size_t>(r.trace[k].vehicle)] = r.trace[k].to;
    dump(k + 1, r.trace[k].round);
  }
  write_atomically((fs::path(dir) / "evolution.csv").string(), out.str());
}

namespace {

class ProgressBar {
 public:
  ProgressBar(std::ostream* out, std::size_t total, std::size_t done)
      : out_(out), total_(total), start_done_(done), start_(std::chrono::steady_clock::now()) {}
  void update(std::size_t done) {
    if (!out_) return;
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    const double rate = seconds > 0 ? static_cast<double>(done - start_done_) / seconds : 0;
    const double left = rate > 0 ? static_cast<double>(total_ - done) / rate : 0;
    const int width = 30;
    const int filled = total_ ? static_cast<int>(width * done / total_) : width;
    char line[160];
    std::snprintf(line, sizeof line, "\r[%-*s] %zu/%zu  %.1f rows/s  %.0f s left ", width,
                  std::string(static_cast<std::size_t>(filled), '#').c_str(), done, total_, rate, left);
    *out_ << line << std::flush;
  }
  void finish() {
    if (out_) *out_ << "\n";
  }

 private:
  std::ostream* out_;
  std::size_t total_, start_done_;
  std::chrono::steady_clock::time_point start_;
};

/// A row as a rank sends it to rank 0: "status stop seconds", the NE list (its size, max Phi
/// and each W, exactly), a line end, the CSV line.
std::string encode_row(const Row& row) {
  std::string head = std::to_string(static_cast<int>(row.status)) + " " + std::to_string(static_cast<int>(row.stop)) +
                     " " + format_number(row.seconds);
  if (row.equilibria) {
    char buffer[32];
    head += " " + std::to_string(row.equilibria->welfares.size());
    std::snprintf(buffer, sizeof buffer, " %a", row.equilibria->max_potential);
    head += buffer;
    for (double x : row.equilibria->welfares) {
      std::snprintf(buffer, sizeof buffer, " %a", x);
      head += buffer;
    }
  } else {
    head += " 0";
  }
  return head + "\n" + row.line;
}

Row decode_row(const std::string& text) {
  const std::size_t end = text.find('\n');
  if (end == std::string::npos) throw std::logic_error("a row message without its line");
  std::istringstream head(text.substr(0, end));
  int status = 0, stop = 0;
  Row row;
  std::size_t listed = 0;
  head >> status >> stop >> row.seconds >> listed;
  if (listed > 0) {
    auto list = std::make_shared<EquilibriumList>();
    std::string word;
    head >> word;
    list->max_potential = std::strtod(word.c_str(), nullptr);
    list->welfares.resize(listed);
    for (double& w : list->welfares) {
      head >> word;
      w = std::strtod(word.c_str(), nullptr);
    }
    row.equilibria = std::move(list);
  }
  row.status = static_cast<Status>(status);
  row.stop = static_cast<StopReason>(stop);
  row.line = text.substr(end + 1);
  return row;
}

/// A rough cost of solving an instance with the study's solvers, in no particular unit:
/// only ratios matter (it balances shards and orders the ranks' queue). On the paper's
/// study the time of an instance's solves grows like P^0.19 with P the profile count of
/// its largest sub-game (log-log correlation 0.94 over its 1,600 instances), plus a
/// constant that every solve pays.
double estimated_cost(const Game& game) {
  double cost = 1;
  for (const std::vector<int>& group : independent_subgames(game)) {
    double log_profiles = 0;
    for (int i : group) log_profiles += std::log(static_cast<double>(game.action_count(i)));
    cost += std::exp(0.19 * std::min(log_profiles, 2000.0));
  }
  return cost;
}

/// What this run solves: the items (instance x solver) of the selected instances, in the
/// order of runs.csv. Item k is solver k % S of instance selected[k / S].
struct Plan {
  const StudyConfig* c = nullptr;
  std::vector<std::string> columns;
  std::vector<InstanceSpec> instances;   ///< the whole study's
  std::vector<double> costs;             ///< per instance, when shards or ranks need them
  std::vector<std::size_t> selected;     ///< this run's instances, ascending
  std::vector<std::size_t> claim_order;  ///< the items in the order they are handed out

  std::size_t solvers() const { return c->solvers.size(); }
  std::size_t items() const { return selected.size() * solvers(); }
  std::size_t instance(std::size_t item) const { return selected[item / solvers()]; }
  const StudySolver& solver(std::size_t item) const { return c->solvers[item % solvers()]; }
  /// The item's number in the whole study: what landed.csv records, whatever the shard.
  std::uint64_t study_item(std::size_t item) const { return instance(item) * solvers() + item % solvers(); }
  std::optional<std::size_t> item_of(std::uint64_t study_item) const {
    const std::size_t which = static_cast<std::size_t>(study_item / solvers());
    const auto at = std::lower_bound(selected.begin(), selected.end(), which);
    if (at == selected.end() || *at != which) return std::nullopt;
    return static_cast<std::size_t>(at - selected.begin()) * solvers() +
           static_cast<std::size_t>(study_item % solvers());
  }
};

/// Longest-first greedy over K bins (ties to the lowest index): a deterministic split
/// whose busiest shard is within 4/3 of the best possible.
std::vector<std::size_t> shard_instances(const std::vector<double>& costs, StudyShard shard) {
  std::vector<std::size_t> by_cost(costs.size());
  for (std::size_t i = 0; i < by_cost.size(); ++i) by_cost[i] = i;
  std::stable_sort(by_cost.begin(), by_cost.end(), [&](std::size_t a, std::size_t b) { return costs[a] > costs[b]; });
  std::vector<double> load(static_cast<std::size_t>(shard.count), 0.0);
  std::vector<std::size_t> mine;
  for (std::size_t i : by_cost) {
    const auto k = static_cast<std::size_t>(std::min_element(load.begin(), load.end()) - load.begin());
    load[k] += costs[i];
    if (static_cast<int>(k) == shard.index - 1) mine.push_back(i);
  }
  std::sort(mine.begin(), mine.end());
  return mine;
}

Plan make_plan(const StudyConfig& c, StudyShard shard, bool distributed) {
  Plan plan;
  plan.c = &c;
  plan.columns = runs_columns(c);
  plan.instances = study_instances(c);
  if (shard.active() || distributed) {
    for (const InstanceSpec& spec : plan.instances) plan.costs.push_back(estimated_cost(Game(make_instance(c, spec))));
  }
  if (shard.active()) {
    plan.selected = shard_instances(plan.costs, shard);
  } else {
    plan.selected.resize(plan.instances.size());
    for (std::size_t i = 0; i < plan.selected.size(); ++i) plan.selected[i] = i;
  }
  plan.claim_order.resize(plan.items());
  for (std::size_t k = 0; k < plan.claim_order.size(); ++k) plan.claim_order[k] = k;
  if (distributed) {
    // Dearest instances first, so that no rank is left with a long solve at the end.
    std::stable_sort(plan.claim_order.begin(), plan.claim_order.end(), [&](std::size_t a, std::size_t b) {
      return plan.costs[plan.instance(a)] > plan.costs[plan.instance(b)];
    });
  }
  return plan;
}

/// shard.json: which shard a directory holds, of how many, and its instances.
std::string shard_text(const Plan& plan, StudyShard shard) {
  if (!shard.active()) return "";
  nlohmann::ordered_json j;
  j["format"] = "platoon-shard/1";
  j["shard"] = shard.index;
  j["of"] = shard.count;
  j["study_instances"] = plan.instances.size();
  j["instances"] = plan.selected;
  return j.dump() + "\n";
}

/// Whether a directory's config.json is of the same study as `config`: the pairs summary.md
/// compares (`compare`) are not part of it, since they change no row.
bool same_study(const std::string& stored, const std::string& config) {
  if (stored == config) return true;
  const auto without_pairs = [](const std::string& text) {
    nlohmann::ordered_json j = nlohmann::ordered_json::parse(text, nullptr, false);
    if (j.is_object()) j.erase("compare");
    return j;
  };
  const nlohmann::ordered_json a = without_pairs(stored);
  return !a.is_discarded() && a == without_pairs(config);
}

/// The complete lines of a file being appended to (a half-written last line is dropped).
std::vector<std::string> complete_lines(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::vector<std::string> lines;
  std::string line;
  while (std::getline(in, line)) {
    if (in.eof()) break;  // no line end: cut short while it was written
    lines.push_back(std::move(line));
  }
  return lines;
}

/// The rows an earlier run of the same study (and shard) left in `dir`, by item (empty:
/// none): runs.csv's rows by position, and landed.csv's by study item. Refuses a directory
/// that holds another study or another shard of it.
std::vector<std::string> earlier_rows(const fs::path& dir, const std::string& config, const std::string& shard,
                                      const std::string& header, const Plan& plan) {
  const fs::path runs = dir / "runs.csv", landed = dir / "landed.csv";
  if (!fs::exists(runs) && !fs::exists(landed)) return {};
  if (!same_study(file_bytes((dir / "config.json").string()), config)) {
    throw InvalidInput(dir.string(),
                       "holds results of a different study (config.json differs); choose another --output");
  }
  const std::string old_shard = fs::exists(dir / "shard.json") ? file_bytes((dir / "shard.json").string()) : "";
  if (old_shard != shard) {
    throw InvalidInput(dir.string(),
                       old_shard.empty() ? "holds a whole run of this study, not a shard; choose another --output"
                       : shard.empty()   ? "holds a shard of this study (shard.json); merge it with `platoon "
                                           "merge`, or choose another --output"
                                         : "holds another shard of this study (shard.json differs); choose "
                                           "another --output");
  }
  std::vector<std::string> rows(plan.items());
  std::vector<std::string> lines = complete_lines(runs);
  if (!lines.empty()) {
    if (lines.front() != header) {
      throw InvalidInput(runs.string(), "has an unexpected header (written by another version of the program?)");
    }
    if (lines.size() - 1 > rows.size()) throw InvalidInput(runs.string(), "has more rows than the study");
    for (std::size_t k = 1; k < lines.size(); ++k) rows[k - 1] = std::move(lines[k]);
  }
  lines = complete_lines(landed);
  if (!lines.empty() && lines.front() == "item," + header) {
    for (std::size_t k = 1; k < lines.size(); ++k) {
      const std::size_t comma = lines[k].find(',');
      char* end = nullptr;
      const unsigned long long study_item = std::strtoull(lines[k].c_str(), &end, 10);
      if (comma == std::string::npos || end != lines[k].c_str() + comma) continue;
      if (const std::optional<std::size_t> item = plan.item_of(study_item)) rows[*item] = lines[k].substr(comma + 1);
    }
  }
  return rows;
}

/// Which earlier rows to keep: those whose provenance matches what this run would write,
/// the same program and the same fingerprint (instance content, solver, options, limits).
std::vector<std::string> reusable_rows(const Plan& plan, std::vector<std::string> rows, StudyOutcome& outcome) {
  const auto at = [&](const char* name) {
    return static_cast<std::size_t>(std::find(plan.columns.begin(), plan.columns.end(), name) - plan.columns.begin());
  };
  const std::size_t fingerprint = at("fingerprint"), program = at("program");
  std::size_t built = ~std::size_t{0};
  std::unique_ptr<Instance> instance;
  for (std::size_t item = 0; item < rows.size(); ++item) {
    if (rows[item].empty()) continue;
    const std::vector<std::string> cells = csv_cells(rows[item]);
    if (cells.size() != plan.columns.size() || cells[program] != program_version()) {
      ++outcome.reprogrammed;
      rows[item].clear();
      continue;
    }
    if (plan.instance(item) != built) {
      built = plan.instance(item);
      instance = std::make_unique<Instance>(make_instance(*plan.c, plan.instances[built]));
    }
    if (cells[fingerprint] != row_fingerprint(*plan.c, *instance, plan.solver(item))) {
      ++outcome.changed;
      rows[item].clear();
      continue;
    }
    ++outcome.resumed;
  }
  return rows;
}

/// The NE of an instance listed again, for the ranks of a row solved now when the
/// enumeration's own row was kept from an earlier run (its list is not in runs.csv); null
/// when the kept row did not list every NE or listing them again does not finish.
std::shared_ptr<const EquilibriumList> relist_equilibria(const Plan& plan, std::size_t item,
                                                         const std::vector<std::string>& cells) {
  const StudySolver& solver = plan.solver(item);
  const SolverEntry& entry = *solver.solver;
  const auto at = [&](const char* name) -> const std::string& {
    static const std::string none;
    const auto k =
        static_cast<std::size_t>(std::find(plan.columns.begin(), plan.columns.end(), name) - plan.columns.begin());
    return k < cells.size() ? cells[k] : none;
  };
  if (entry.fleet_players || at("equilibrium_count_exact") != "true" || entry.option("max-listed") == nullptr) {
    return nullptr;
  }
  const OptionValues resolved = entry.resolve(solver.values);
  if (std::stod(at("equilibrium_count")) > static_cast<double>(resolved.get_integer("max-listed"))) {
    return nullptr;
  }
  const Game game(make_instance(*plan.c, plan.instances[plan.instance(item)]));
  Options options;
  options.limits = plan.c->limits;
  options.values = solver.values;
  return equilibrium_list(entry, entry.solve(game, options, Hooks{}), game);
}

/// The comparison cells of one instance's rows (`rows`, its solvers in order, from item
/// `first`): recomputed unless every row was kept from an earlier run, which computed them.
void fill_instance_comparisons(const Plan& plan, std::size_t first, Row* rows) {
  const std::size_t count = plan.solvers();
  if (std::all_of(rows, rows + count, [](const Row& r) { return r.reused; })) return;
  std::vector<std::vector<std::string>> cells;
  std::vector<const SolverEntry*> entries;
  std::vector<std::string> labels;
  std::shared_ptr<const EquilibriumList> list;
  for (std::size_t k = 0; k < count; ++k) {
    cells.push_back(csv_cells(rows[k].line));
    entries.push_back(plan.solver(first + k).solver);
    labels.push_back(plan.solver(first + k).label);
    if (rows[k].equilibria) list = rows[k].equilibria;
  }
  for (std::size_t k = 0; k < count && !list; ++k) {
    if (rows[k].reused) list = relist_equilibria(plan, first + k, cells[k]);
  }
  fill_comparison_cells(plan.columns, entries, labels, plan.c->reference, list.get(), cells);
  for (std::size_t k = 0; k < count; ++k) {
    std::string line;
    for (std::size_t c = 0; c < cells[k].size(); ++c) line += (c ? "," : "") + cells[k][c];
    rows[k].line = std::move(line);
  }
}

/// The rows of a run on the process that writes them: each lands in landed.csv at once
/// (any order) and in runs.csv once every row before it has (item order), an instance's
/// rows together, with the comparison cells they give each other.
class RowTable {
 public:
  RowTable(std::size_t items, std::ofstream& runs, std::ofstream& landed, const Plan& plan)
      : rows_(items), ready_(items, 0), runs_(runs), landed_(landed), plan_(plan) {}

  void reuse(std::size_t item, std::string line) {
    rows_[item].line = std::move(line);
    rows_[item].reused = true;
    ready_[item] = 1;
    ++reused_count_;
    landed_ << plan_.study_item(item) << "," << rows_[item].line << "\n";
  }
  bool reused(std::size_t item) const { return rows_[item].reused; }

  void land(std::size_t item, Row row) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (ready_[item]) return;  // a rank sent it twice: keep the first
    landed_ << plan_.study_item(item) << "," << row.line << "\n";
    landed_.flush();
    rows_[item] = std::move(row);
    ready_[item] = 1;
    ++landed_count_;
    cv_.notify_all();
  }

  /// Writes to runs.csv the instances next in item order whose rows have all landed;
  /// returns how many rows it holds.
  std::size_t drain(StudyOutcome& outcome) {
    std::lock_guard<std::mutex> lock(mutex_);
    const std::size_t count = plan_.solvers();
    while (next_instance_landed()) {
      fill_instance_comparisons(plan_, written_, &rows_[written_]);
      for (std::size_t k = written_; k < written_ + count; ++k) {
        Row& row = rows_[k];
        runs_ << row.line << "\n";
        if (!row.reused && row.status == Status::limit_reached) ++outcome.limit_rows;
        std::string().swap(row.line);
        row.equilibria.reset();
      }
      written_ += count;
    }
    runs_.flush();
    return written_;
  }

  /// Waits until the next row in order lands, `also` holds, or `timeout` passes.
  template <class Predicate>
  void wait(std::chrono::microseconds timeout, Predicate also) {
    std::unique_lock<std::mutex> lock(mutex_);
    cv_.wait_for(lock, timeout, [&] { return next_instance_landed() || also(); });
  }
  void notify() {
    std::lock_guard<std::mutex> lock(mutex_);
    cv_.notify_all();
  }
  std::size_t written() const { return written_; }
  std::size_t total() const { return rows_.size(); }
  /// Rows done: kept from an earlier run or landed in this one.
  std::size_t done() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return reused_count_ + landed_count_;
  }

 private:
  /// Every row of the next instance to write has landed (call with the mutex held).
  bool next_instance_landed() const {
    const auto from = ready_.begin() + static_cast<std::ptrdiff_t>(written_);
    return written_ < rows_.size() &&
           std::all_of(from, from + static_cast<std::ptrdiff_t>(plan_.solvers()), [](char r) { return r != 0; });
  }

  std::vector<Row> rows_;
  std::vector<char> ready_;
  std::ofstream& runs_;
  std::ofstream& landed_;
  const Plan& plan_;
  std::size_t written_ = 0, reused_count_ = 0, landed_count_ = 0;
  mutable std::mutex mutex_;
  std::condition_variable cv_;
};

/// The items still to solve, handed out once each in the plan's claim order.
class ItemQueue {
 public:
  ItemQueue(const Plan& plan, const RowTable& table) {
    for (std::size_t item : plan.claim_order) {
      if (table.reused(item)) continue;
      order_.push_back(item);
      cost_.push_back(plan.costs.empty() ? 1.0 : plan.costs[plan.instance(item)]);
      remaining_cost_ += cost_.back();
    }
  }
  std::optional<std::size_t> next() {
    std::lock_guard<std::mutex> lock(mutex_);
    if (closed_ || next_ == order_.size()) return std::nullopt;
    remaining_cost_ -= cost_[next_];
    return order_[next_++];
  }
  /// The next items for a rank of `ranks`: a chunk worth about a (4 x ranks)-th of the
  /// estimated work left, at least one item (guided self-scheduling, weighted by cost),
  /// so that cheap items travel in bulk and dear ones alone; none when there is no more.
  std::vector<std::uint64_t> next_chunk(int ranks) {
    std::lock_guard<std::mutex> lock(mutex_);
    std::vector<std::uint64_t> chunk;
    if (closed_) return chunk;
    const double target = remaining_cost_ / (4.0 * ranks);
    double taken = 0;
    while (next_ < order_.size() && chunk.size() < 512 && (chunk.empty() || taken + cost_[next_] <= target)) {
      taken += cost_[next_];
      remaining_cost_ -= cost_[next_];
      chunk.push_back(order_[next_++]);
    }
    return chunk;
  }
  void close() {
    std::lock_guard<std::mutex> lock(mutex_);
    closed_ = true;
  }

 private:
  std::vector<std::size_t> order_;
  std::vector<double> cost_;  ///< estimated, per entry of order_
  double remaining_cost_ = 0;
  std::size_t next_ = 0;
  bool closed_ = false;
  std::mutex mutex_;
};

}  // namespace

int usable_cores() {
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof set, &set) == 0) return std::max(1, CPU_COUNT(&set));
  return std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
}

namespace {

/// The solver threads of one process: each claims an item, solves it and lands its row,
/// until claims run out, Ctrl-C, or a solve fails (the first failure is kept for join).
class SolverThreads {
 public:
  using Claim = std::function<std::optional<std::size_t>()>;
  using Land = std::function<void(std::size_t, Row)>;

  SolverThreads(const Plan& plan, const StudyRun& run, Claim claim, Land land, std::function<void()> exited)
      : plan_(plan), run_(run), claim_(std::move(claim)), land_(std::move(land)), exited_(std::move(exited)) {
    const int count = run.threads > 0 ? run.threads : usable_cores();
    running_ = count;
    for (int t = 0; t < count; ++t) pool_.emplace_back([this] { work(); });
  }
  ~SolverThreads() { (void)join(); }
  SolverThreads(const SolverThreads&) = delete;
  SolverThreads& operator=(const SolverThreads&) = delete;

  void stop() { stop_ = true; }
  bool stopped() const { return stop_.load(); }
  bool finished() const { return running_.load() == 0; }
  /// Waits for every thread; the first failure of a solve, or null.
  std::exception_ptr join() {
    for (auto& t : pool_) {
      if (t.joinable()) t.join();
    }
    return failure_;
  }

 private:
  void work() {
    std::unique_ptr<Game> game;
    std::size_t game_instance = ~std::size_t{0};
    while (!stop_.load()) {
      const std::optional<std::size_t> item = claim_();
      if (!item) break;
      try {
        const std::size_t which = plan_.instance(*item);
        if (which != game_instance) {
          game = std::make_unique<Game>(make_instance(*plan_.c, plan_.instances[which]));
          game_instance = which;
        }
        Row row = solve_row(*plan_.c, plan_.columns, plan_.instances[which], *game, plan_.solver(*item), run_.cancel);
        // A solve cut short by Ctrl-C is not a result: it is redone when the study resumes.
        if (row.stop == StopReason::cancelled) {
          stop_ = true;
          break;
        }
        land_(*item, std::move(row));
      } catch (...) {
        std::lock_guard<std::mutex> lock(mutex_);
        if (!failure_) failure_ = std::current_exception();
        stop_ = true;
      }
      if (run_.cancel && run_.cancel->load()) stop_ = true;
    }
    --running_;
    exited_();
  }

  const Plan& plan_;
  const StudyRun& run_;
  Claim claim_;
  Land land_;
  std::function<void()> exited_;
  std::vector<std::thread> pool_;
  std::atomic<int> running_{0};
  std::atomic<bool> stop_{false};
  std::mutex mutex_;
  std::exception_ptr failure_;
};

bool cancelled(const StudyRun& run) { return run.cancel != nullptr && run.cancel->load(); }

/// One process alone: its threads solve every item.
void solve_here(const Plan& plan, const StudyRun& run, RowTable& table, ItemQueue& queue, StudyOutcome& outcome) {
  SolverThreads threads(
      plan, run, [&] { return queue.next(); }, [&](std::size_t item, Row row) { table.land(item, std::move(row)); },
      [&] { table.notify(); });
  ProgressBar bar(run.progress, table.total(), table.drain(outcome));
  while (table.drain(outcome) < table.total() && !threads.finished()) {
    table.wait(std::chrono::milliseconds(200), [&] { return threads.finished(); });
    if (cancelled(run)) {
      queue.close();
      threads.stop();
    }
    bar.update(table.written());
  }
  const std::exception_ptr failure = threads.join();
  table.drain(outcome);
  bar.update(table.written());  // the bar ends at what was done, not at the last wait's count
  bar.finish();
  if (failure) std::rethrow_exception(failure);
}

/// Rank 0 of an MPI launch: hands out the items (its own threads take them too), lands
/// every rank's rows and counts each rank's share of the work.
void coordinate_ranks(const Plan& plan, const StudyRun& run, RowTable& table, ItemQueue& queue, StudyOutcome& outcome) {
  Ranks& ranks = *run.ranks;
  outcome.loads.assign(static_cast<std::size_t>(ranks.size()), RankLoad{});
  std::mutex load_mutex;
  const auto count = [&](int rank, const Row& row) {
    std::lock_guard<std::mutex> lock(load_mutex);
    RankLoad& load = outcome.loads[static_cast<std::size_t>(rank)];
    ++load.rows;
    load.seconds += row.seconds;
  };
  SolverThreads threads(
      plan, run, [&] { return queue.next(); },
      [&](std::size_t item, Row row) {
        count(0, row);
        table.land(item, std::move(row));
      },
      [] {});
  ProgressBar bar(run.progress, table.total(), table.drain(outcome));
  int listening = ranks.size() - 1;
  std::string remote_failure;
  while (listening > 0 || !threads.finished()) {
    bool heard = false;
    while (const std::optional<RankMessage> m = ranks.poll()) {
      heard = true;
      switch (m->kind) {
        case RankMessage::Kind::request:
          ranks.send_items(m->from, queue.next_chunk(ranks.size()));
          break;
        case RankMessage::Kind::row: {
          Row row = decode_row(m->text);
          if (m->item >= table.total())
            throw std::logic_error("rank " + std::to_string(m->from) + " sent an unknown item");
          count(m->from, row);
          table.land(static_cast<std::size_t>(m->item), std::move(row));
          break;
        }
        case RankMessage::Kind::failure:
          if (remote_failure.empty()) remote_failure = "rank " + std::to_string(m->from) + ": " + m->text;
          queue.close();
          threads.stop();
          break;
        case RankMessage::Kind::bye:
          --listening;
          break;
      }
    }
    table.drain(outcome);
    if (cancelled(run)) {
      queue.close();
      threads.stop();
    }
    bar.update(table.written());
    // Idle: sleep rather than spin, which would take the core from this rank's solvers.
    if (!heard) std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
  const std::exception_ptr failure = threads.join();
  table.drain(outcome);
  bar.update(table.written());  // the bar ends at what was done, not at the last wait's count
  bar.finish();
  if (failure) std::rethrow_exception(failure);
  if (!remote_failure.empty()) throw std::runtime_error(remote_failure);
}

/// A rank other than 0: asks rank 0 for items (one ahead of its idle threads, so they do
/// not wait for the round trip), solves them and sends the rows back. Only this thread
/// calls MPI.
void serve_rank_zero(const Plan& plan, const StudyRun& run) {
  Ranks& ranks = *run.ranks;
  std::mutex mutex;
  std::condition_variable cv;
  std::deque<std::size_t> inbox;
  std::vector<std::pair<std::size_t, Row>> outbox;
  bool no_more = false;
  std::size_t waiting = 0;
  SolverThreads threads(
      plan, run,
      [&]() -> std::optional<std::size_t> {
        std::unique_lock<std::mutex> lock(mutex);
        ++waiting;
        cv.notify_all();
        cv.wait(lock, [&] { return !inbox.empty() || no_more; });
        --waiting;
        if (inbox.empty()) return std::nullopt;
        const std::size_t item = inbox.front();
        inbox.pop_front();
        return item;
      },
      [&](std::size_t item, Row row) {
        std::lock_guard<std::mutex> lock(mutex);
        outbox.emplace_back(item, std::move(row));
        cv.notify_all();
      },
      [&] {
        std::lock_guard<std::mutex> lock(mutex);
        cv.notify_all();
      });
  for (;;) {
    std::vector<std::pair<std::size_t, Row>> rows;
    bool want = false, done = false;
    {
      std::unique_lock<std::mutex> lock(mutex);
      cv.wait_for(lock, std::chrono::milliseconds(20),
                  [&] { return !outbox.empty() || (!no_more && inbox.size() <= waiting) || threads.finished(); });
      if (threads.stopped() || cancelled(run)) no_more = true;
      rows.swap(outbox);
      want = !no_more && inbox.size() <= waiting;
      done = threads.finished() && rows.empty() && outbox.empty();
      cv.notify_all();
    }
    for (const auto& [item, row] : rows) ranks.send_row(item, encode_row(row));
    if (done) break;
    if (want) {
      const std::vector<std::uint64_t> items = ranks.request_items();
      std::lock_guard<std::mutex> lock(mutex);
      inbox.insert(inbox.end(), items.begin(), items.end());
      if (items.empty()) no_more = true;
      cv.notify_all();
    }
  }
  const std::exception_ptr failure = threads.join();
  if (failure) {
    try {
      std::rethrow_exception(failure);
    } catch (const std::exception& e) {
      ranks.send_failure(e.what());
    } catch (...) {
      ranks.send_failure("unknown error");
    }
  }
  ranks.send_bye();
  if (failure) throw RankStopped(70);
}

/// Refuses, before anything is built or written, a study whose row count alone is absurd.
void check_planned_rows(const StudyConfig& c) {
  if (!c.instances_dir.empty() || c.force) return;
  const double planned = static_cast<double>(c.vehicles.size()) * static_cast<double>(c.windows.size()) *
                         static_cast<double>(c.alphas.size()) * c.seeds * static_cast<double>(c.solvers.size()) *
                         static_cast<double>(std::max<std::size_t>(1, c.fleets.size()));
  if (planned > kMaxEstimatedRows) {
    throw InvalidInput("study", number(planned) + " rows is more than " + number(kMaxEstimatedRows) +
                                    "; set \"force\": true in the config to run it anyway");
  }
}

}  // namespace

StudyShard parse_shard(const std::string& text, const std::string& where) {
  StudyShard shard;
  char slash = 0;
  std::string rest;
  std::istringstream in(text);
  if (!(in >> shard.index >> slash >> shard.count) || slash != '/' || (in >> rest) || shard.count < 1 ||
      shard.index < 1 || shard.index > shard.count) {
    throw InvalidInput(where, "\"" + text + "\" is not a shard I/K with 1 <= I <= K (e.g. 3/8)");
  }
  return shard;
}

const std::string& program_version() {
  static const std::string version = [] {
    std::ifstream in(program_file(), std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    return bytes.empty() ? std::string("unknown") : hash_hex(bytes);
  }();
  return version;
}

std::vector<std::string> runs_columns(const StudyConfig& config) {
  std::vector<std::string> columns = kFrontColumns;
  for (const StudySolver& s : config.solvers) {
    for (const std::string& name : s.solver->csv_columns) {
      if (std::find(columns.begin(), columns.end(), name) == columns.end()) columns.push_back(name);
    }
  }
  columns.insert(columns.end(), comparison_columns().begin(), comparison_columns().end());
  columns.insert(columns.end(), kBackColumns.begin(), kBackColumns.end());
  return columns;
}

StudyOutcome run_study(const StudyConfig& c, const StudyRun& run) {
  const auto start = std::chrono::steady_clock::now();
  Ranks* ranks = run.ranks != nullptr && run.ranks->distributed() ? run.ranks : nullptr;
  const bool writer = ranks == nullptr || ranks->rank() == 0;
  const fs::path dir(run.output_dir);
  const std::string config = config_fingerprint(c);
  Plan plan;
  std::string shard, header;
  std::vector<std::string> kept;
  StudyOutcome outcome;
  // Everything that can refuse the study happens here, on every rank, before any rank
  // starts: an error anywhere stops them all.
  const auto prepare = [&] {
    check_planned_rows(c);
    plan = make_plan(c, run.shard, ranks != nullptr);
    shard = shard_text(plan, run.shard);
    header = header_line(plan.columns);
    if (!writer) return;
    kept = reusable_rows(plan, earlier_rows(dir, config, shard, header, plan), outcome);
    make_output_directory(dir.string());
    write_atomically((dir / "config.json").string(), config);
  };
  if (ranks != nullptr) {
    ranks->agree(prepare);
  } else {
    prepare();
  }
  if (!writer) {
    serve_rank_zero(plan, run);
    return outcome;
  }
  outcome.planned = plan.items();

  const fs::path marker = dir / "INCOMPLETE";
  if (shard.empty()) {
    fs::remove(dir / "shard.json");
  } else {
    write_atomically((dir / "shard.json").string(), shard);
  }
  std::ofstream(marker) << "this study is not finished: rerun the same command to resume\n";
  for (const char* stale : {"summary.csv", "summary.md"}) fs::remove(dir / stale);

  // Both written afresh: kept rows go to landed.csv at once and to runs.csv in item order.
  std::ofstream landed(dir / "landed.csv", std::ios::binary | std::ios::trunc);
  landed << "item," << header << "\n";
  std::ofstream out(dir / "runs.csv", std::ios::binary | std::ios::trunc);
  out << header << "\n";
  RowTable table(plan.items(), out, landed, plan);
  for (std::size_t item = 0; item < kept.size(); ++item) {
    if (!kept[item].empty()) table.reuse(item, std::move(kept[item]));
  }
  landed.flush();
  ItemQueue queue(plan, table);
  if (ranks != nullptr) {
    coordinate_ranks(plan, run, table, queue, outcome);
  } else {
    solve_here(plan, run, table, queue, outcome);
  }
  outcome.rows = table.written();
  outcome.kept = table.done();
  out.close();
  landed.close();
  outcome.interrupted = outcome.rows < plan.items();
  if (!outcome.interrupted) {
    fs::remove(dir / "landed.csv");
    // A shard's summaries would be of part of the study: merge_shards writes them.
    if (!run.shard.active()) {
      write_summaries(dir.string());
      // The convergence example belongs to generated studies: instance files have their own.
      if (c.instances_dir.empty()) write_evolution(c, dir.string());
    }
    fs::remove(marker);
  }
  outcome.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return outcome;
}

}  // namespace platoon
