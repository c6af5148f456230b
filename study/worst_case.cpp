// The worst-case instance search: the losses, the box of instances, the config, the
// random baseline and the runs over threads with their files.
#include "study/worst_case.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <filesystem>
#include <map>
#include <mutex>
#include <sstream>
#include <thread>

#include "model/errors.hpp"
#include "model/evaluation.hpp"
#include "model/generator.hpp"
#include "model/json_reader.hpp"
#include "solvers/enumeration/enumerate.hpp"
#include "solvers/registry.hpp"
#include "solvers/report_format.hpp"
#include "study/study.hpp"
#if PLATOON_HAS_NLOPT
#include "study/worst_nlopt.hpp"
#endif

namespace platoon {
namespace fs = std::filesystem;
namespace {

const std::vector<std::string> kGlobalAlgorithms = {"DIRECT-L", "CRS2-LM", "ISRES", "MLSL", "ESCH"};
const std::vector<std::string> kLocalAlgorithms = {"Sbplx", "COBYLA", "Nelder-Mead"};
constexpr double kSkippedValue = -1;  // what an optimiser sees for an instance without a loss

std::string join(const std::vector<std::string>& items) {
  std::string out;
  for (const std::string& s : items) out += (out.empty() ? "" : ", ") + s;
  return out;
}

bool contains(const std::vector<std::string>& items, const std::string& s) {
  return std::find(items.begin(), items.end(), s) != items.end();
}

/// A registered solver with its resolved default options, solved under given limits.
struct Solve {
  const SolverEntry* entry;
  Options options;
  explicit Solve(const char* name, const OptionValues& values = {}) : entry(find_solver(name)) {
    if (entry == nullptr) throw std::logic_error(std::string("the worst-case search needs solver ") + name);
    options.values = entry->resolve(values);
  }
  Result operator()(const Game& game, const Limits& limits) const {
    Options o = options;
    o.limits = limits;
    return entry->entry(game, o, {});
  }
};

const Solve& solver(const char* name) {
  // One resolved table per solver for the whole process: resolving per evaluation would
  // cost as much as a small game's solve.
  static const std::map<std::string, Solve> table = [] {
    OptionValues unlisted;
    unlisted.set("max-listed", std::int64_t{0});
    std::map<std::string, Solve> t;
    t.emplace("enumerate", Solve("enumerate", unlisted));
    t.emplace("optimum", Solve("optimum"));
    t.emplace("potential-max", Solve("potential-max"));
    t.emplace("best-response", Solve("best-response"));
    t.emplace("cooperative-local", Solve("cooperative-local"));
    return t;
  }();
  return table.at(name);
}

/// The result, or the reason it cannot be used (it stopped at a limit).
std::string stopped(const Result& result, const std::string& name) {
  if (result.status != Status::limit_reached) return {};
  return name + " stopped: " + (result.message.empty() ? to_string(result.stop) : result.message);
}

LossValue loss(double denominator, double value, const std::string& what) {
  if (!(denominator > kTolerance)) return {std::nullopt, what + " is not positive"};
  return {(denominator - value) / denominator, {}};
}

LossMeasure parse_measure(const std::string& name, const std::string& path) {
  for (LossMeasure m : loss_measures()) {
    if (to_string(m) == name) return m;
  }
  std::vector<std::string> names;
  for (LossMeasure m : loss_measures()) names.push_back(to_string(m));
  throw InvalidInput(path, "unknown objective \"" + name + "\" (known: " + join(names) + ")");
}

/// A variable: a number (fixed) or {"min": a, "max": b}.
VariableBox read_box(const nlohmann::json& v, const std::string& path, double lowest) {
  if (v.is_number()) {
    const double x = json_number(v, path, lowest);
    return {x, x};
  }
  ObjectReader box(v, path);
  VariableBox out;
  out.min = box.required_number("min", lowest);
  out.max = box.required_number("max", lowest);
  box.finish();
  if (out.max < out.min) throw InvalidInput(box.path_of("max"), "must be at least min");
  return out;
}

nlohmann::ordered_json box_json(const VariableBox& box) {
  if (!box.free()) return box.min;
  return {{"min", box.min}, {"max", box.max}};
}

double on_box(const VariableBox& box, double unit) { return box.min + (box.max - box.min) * unit; }

std::uint64_t mix(std::uint64_t h, std::uint64_t x) {
  h ^= x + 0x9e3779b97f4a7c15ULL + (h << 6) + (h >> 2);
  return h;
}

std::uint64_t name_hash(const std::string& s) {
  std::uint64_t h = 14695981039346656037ULL;
  for (unsigned char c : s) h = (h ^ c) * 1099511628211ULL;
  return h;
}

/// Counts one start's evaluations, keeps its best point and its progress, and says when
/// the start must end (its budget, the time limit, Ctrl-C).
class Tracker {
 public:
  Tracker(const SearchConfig& config, const InstanceBox& box, LossMeasure objective, std::int64_t budget,
          const std::atomic<bool>* cancel, SearchRun& run)
      : config_(config), box_(box), objective_(objective), budget_(budget), cancel_(cancel), run_(run) {}

  bool done() {
    if (run_.evaluations >= budget_) return true;
    if (cancel_ != nullptr && cancel_->load()) return true;
    if (config_.time_limit > 0 && seconds() >= config_.time_limit) {
      run_.time_limited = true;
      return true;
    }
    return false;
  }

  double operator()(const std::vector<double>& unit) {
    const Game game(box_.instance(unit));
    const LossValue v = measure_loss(game, objective_, config_.solve_limits);
    ++run_.evaluations;
    run_.seconds = seconds();
    if (!v.value) {
      ++run_.skipped;
      if (run_.skip_example.empty()) run_.skip_example = v.skipped;
      return kSkippedValue;
    }
    if (!run_.found || *v.value > run_.best) {
      run_.found = true;
      run_.best = *v.value;
      run_.best_evaluation = run_.evaluations;
      run_.best_seconds = run_.seconds;
      run_.best_point = unit;
      run_.progress.push_back({run_.evaluations, run_.seconds, run_.best});
    }
    return *v.value;
  }

 private:
  double seconds() const { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count(); }

  const SearchConfig& config_;
  const InstanceBox& box_;
  LossMeasure objective_;
  std::int64_t budget_;
  const std::atomic<bool>* cancel_;
  SearchRun& run_;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

/// One start of one algorithm with its own budget and seed.
SearchRun search_start(const SearchConfig& config, const InstanceBox& box, LossMeasure objective,
                       const std::string& algorithm, std::int64_t budget, std::uint64_t seed,
                       const std::atomic<bool>* cancel) {
  SearchRun run;
  run.objective = objective;
  run.vehicles = box.vehicles();
  run.algorithm = algorithm;
  Tracker track(config, box, objective, budget, cancel, run);
  Rng rng(seed);
  std::vector<double> start(static_cast<std::size_t>(box.dimension()));
  for (double& x : start) x = rng.uniform();
  if (algorithm == "random") {
    while (!track.done()) {
      track(start);
      for (double& x : start) x = rng.uniform();
    }
    return run;
  }
#if PLATOON_HAS_NLOPT
  nlopt_maximise(
      algorithm, config.local, start, budget, config.polish_share, seed,
      [&](const std::vector<double>& unit) { return track(unit); }, [&] { return track.done(); });
#else
  throw std::logic_error("search_start: " + algorithm + " needs NLopt");
#endif
  return run;
}

/// The starts of one algorithm as one run: evaluations counted through the starts in order.
SearchRun merge_starts(std::vector<SearchRun> starts) {
  SearchRun out = starts.front();
  out.evaluations = out.skipped = 0;
  out.seconds = 0;
  out.found = false;
  out.progress.clear();
  out.time_limited = false;
  for (const SearchRun& s : starts) {
    for (const SearchProgress& p : s.progress) {
      if (!out.found || p.best > out.best) {
        out.found = true;
        out.best = p.best;
        out.best_evaluation = out.evaluations + p.evaluation;
        out.best_seconds = out.seconds + p.seconds;
        out.progress.push_back({out.best_evaluation, out.best_seconds, p.best});
        if (p.best == s.best) out.best_point = s.best_point;
      }
    }
    if (out.skip_example.empty()) out.skip_example = s.skip_example;
    out.evaluations += s.evaluations;
    out.skipped += s.skipped;
    out.seconds += s.seconds;
    out.time_limited = out.time_limited || s.time_limited;
  }
  return out;
}

/// DIRECT-L draws no random numbers: its starts would repeat one search, so it has one.
int starts_of(const SearchConfig& config, const std::string& algorithm) {
  return algorithm == "DIRECT-L" ? 1 : config.starts;
}

std::int64_t start_budget(const SearchConfig& config, const std::string& algorithm, int start) {
  const int starts = starts_of(config, algorithm);
  const std::int64_t share = config.evaluations / starts;
  return share + (start < config.evaluations % starts ? 1 : 0);
}

/// Each start's own stream: from the config's seed and the cell's names, so adding an
/// algorithm or an objective changes no other cell's run.
std::uint64_t start_seed(const SearchConfig& config, LossMeasure objective, int vehicles, const std::string& algorithm,
                         int start) {
  std::uint64_t h = mix(config.seed, name_hash(to_string(objective)));
  h = mix(h, static_cast<std::uint64_t>(vehicles));
  h = mix(h, name_hash(algorithm));
  return mix(h, static_cast<std::uint64_t>(start));
}

std::string number(double x) { return format_number(x); }

/// Free text as one CSV cell: no commas or line breaks.
std::string csv_text(std::string text) {
  std::replace(text.begin(), text.end(), ',', ';');
  std::replace(text.begin(), text.end(), '\n', ' ');
  return text;
}

std::string worst_file(const SearchRun& run) {
  return "worst/" + to_string(run.objective) + "-n" + std::to_string(run.vehicles) + ".json";
}

/// The run of `runs[first, last)` with the highest value, reached in the fewest evaluations.
const SearchRun* worst_of(const std::vector<SearchRun>& runs, std::size_t first, std::size_t last, bool random) {
  const SearchRun* best = nullptr;
  for (std::size_t k = first; k < last; ++k) {
    const SearchRun& r = runs[k];
    if (!r.found || (r.algorithm == "random") != random) continue;
    if (best == nullptr || r.best > best->best || (r.best == best->best && r.best_evaluation < best->best_evaluation)) {
      best = &r;
    }
  }
  return best;
}

void write_outputs(const SearchConfig& config, const std::vector<SearchRun>& runs, const std::string& dir,
                   const std::map<int, InstanceBox>& boxes) {
  make_output_directory(dir);
  make_output_directory((fs::path(dir) / "worst").string());
  write_atomically((fs::path(dir) / "config.json").string(), search_config_to_json(config).dump(2) + "\n");

  std::ostringstream csv;
  csv << "objective,N,algorithm,evaluations,skipped,seconds,found,best,best_evaluation,best_seconds,time_limited,"
         "skipped_because\n";
  std::ostringstream progress;
  progress << "objective,N,algorithm,evaluation,seconds,best\n";
  for (const SearchRun& r : runs) {
    csv << to_string(r.objective) << ',' << r.vehicles << ',' << r.algorithm << ',' << r.evaluations << ',' << r.skipped
        << ',' << number(r.seconds) << ',' << (r.found ? "true" : "false") << ',' << (r.found ? number(r.best) : "")
        << ',' << (r.found ? std::to_string(r.best_evaluation) : "") << ',' << (r.found ? number(r.best_seconds) : "")
        << ',' << (r.time_limited ? "true" : "false") << ',' << csv_text(r.skip_example) << '\n';
    for (const SearchProgress& p : r.progress) {
      progress << to_string(r.objective) << ',' << r.vehicles << ',' << r.algorithm << ',' << p.evaluation << ','
               << number(p.seconds) << ',' << number(p.best) << '\n';
    }
  }
  write_atomically((fs::path(dir) / "runs.csv").string(), csv.str());
  write_atomically((fs::path(dir) / "progress.csv").string(), progress.str());

  std::ostringstream md;
  md << "# Worst-case search: " << config.name << "\n\n"
     << "Each evaluation is exact (enumerate, optimum, potential-max, best-response, cooperative-local); "
     << config.evaluations << " evaluations per algorithm, objective and N";
  if (config.starts > 1) md << " (" << config.starts << " starts each, DIRECT-L one)";
  md << ". Worst = the highest loss found; ties go to the algorithm that needed fewest evaluations.\n";
  std::ostringstream worst_csv;
  worst_csv << "objective,N,worst,algorithm,evaluations,seconds,random,file\n";
  struct Against {
    int above = 0, tied = 0, below = 0;
    double margin = 0;  // sum of (its worst - random's worst)
  };
  std::map<std::string, Against> beat;
  const std::size_t per_cell = config.algorithms.size();
  for (std::size_t o = 0; o < config.objectives.size(); ++o) {
    md << "\n## " << to_string(config.objectives[o]) << "\n\n"
       << "| N | worst found | by | after evaluations | after s | random sampling | instance |\n"
       << "| --- | --- | --- | --- | --- | --- | --- |\n";
    for (std::size_t v = 0; v < config.vehicles.size(); ++v) {
      const std::size_t first = (o * config.vehicles.size() + v) * per_cell;
      const SearchRun* worst = worst_of(runs, first, first + per_cell, false);
      const SearchRun* random = worst_of(runs, first, first + per_cell, true);
      const SearchRun* any = worst;
      if (any == nullptr || (random != nullptr && random->best > any->best)) any = random;
      md << "| " << config.vehicles[v] << " | " << (any ? number(any->best) : "none") << " | "
         << (any ? any->algorithm : "-") << " | " << (any ? std::to_string(any->best_evaluation) : "-") << " | "
         << (any ? number(any->best_seconds) : "-") << " | " << (random ? number(random->best) : "-") << " | ";
      if (any != nullptr) {
        Instance worst_instance = boxes.at(any->vehicles).instance(any->best_point);
        worst_instance.name = config.name + "-" + to_string(any->objective) + "-n" + std::to_string(any->vehicles);
        write_atomically((fs::path(dir) / worst_file(*any)).string(), instance_to_json(worst_instance));
        md << worst_file(*any);
        worst_csv << to_string(any->objective) << ',' << any->vehicles << ',' << number(any->best) << ','
                  << any->algorithm << ',' << any->best_evaluation << ',' << number(any->best_seconds) << ','
                  << (random ? number(random->best) : "") << ',' << worst_file(*any) << '\n';
      }
      md << " |\n";
      for (std::size_t k = first; k < first + per_cell && random != nullptr; ++k) {
        if (runs[k].algorithm == "random" || !runs[k].found) continue;
        Against& b = beat[runs[k].algorithm];
        const double d = runs[k].best - random->best;
        (d > 0 ? b.above : d < 0 ? b.below : b.tied) += 1;
        b.margin += d;
      }
    }
  }
  if (!beat.empty()) {
    md << "\n## Against random sampling\n\nCells (objective x N) where the algorithm's worst loss is above, equal "
          "to or below random sampling's with the same budget, and the mean difference.\n\n"
          "| algorithm | above | tied | below | mean difference |\n| --- | --- | --- | --- | --- |\n";
    for (const std::string& a : config.algorithms) {
      if (beat.count(a) == 0) continue;
      const Against& b = beat[a];
      md << "| " << a << " | " << b.above << " | " << b.tied << " | " << b.below << " | "
         << number(b.margin / (b.above + b.tied + b.below)) << " |\n";
    }
  }
  write_atomically((fs::path(dir) / "summary.md").string(), md.str());
  write_atomically((fs::path(dir) / "worst.csv").string(), worst_csv.str());
}

}  // namespace

std::string to_string(LossMeasure measure) {
  switch (measure) {
    case LossMeasure::stability:
      return "stability-loss";
    case LossMeasure::cooperative:
      return "cooperative-loss";
    case LossMeasure::dynamics:
      return "dynamics-loss";
    case LossMeasure::potential_max:
      return "potential-max-loss";
    case LossMeasure::anarchy:
      return "anarchy-loss";
  }
  return "loss";
}

const std::vector<LossMeasure>& loss_measures() {
  static const std::vector<LossMeasure> all{LossMeasure::stability, LossMeasure::cooperative, LossMeasure::dynamics,
                                            LossMeasure::potential_max, LossMeasure::anarchy};
  return all;
}

LossValue measure_loss(const Game& game, LossMeasure measure, const Limits& limits) {
  const auto welfare_of = [&](const Result& r) { return evaluate(game, r.profile).welfare; };
  if (measure == LossMeasure::stability || measure == LossMeasure::anarchy || measure == LossMeasure::dynamics) {
    const Result ne = solver("enumerate")(game, limits);
    if (std::string why = stopped(ne, "enumerate"); !why.empty()) return {std::nullopt, why};
    const auto* summary = ne.report_as<EquilibriumSummary>();
    if (measure == LossMeasure::stability) return loss(summary->social_optimum, summary->best_welfare, "W*");
    if (measure == LossMeasure::anarchy) return loss(summary->social_optimum, summary->worst_welfare, "W*");
    const Result brd = solver("best-response")(game, limits);
    if (std::string why = stopped(brd, "best-response"); !why.empty()) return {std::nullopt, why};
    return loss(summary->best_welfare, welfare_of(brd), "the best NE's W");
  }
  const Result optimum = solver("optimum")(game, limits);
  if (std::string why = stopped(optimum, "optimum"); !why.empty()) return {std::nullopt, why};
  const double w_star = welfare_of(optimum);
  const char* other = measure == LossMeasure::cooperative ? "cooperative-local" : "potential-max";
  const Result r = solver(other)(game, limits);
  if (std::string why = stopped(r, other); !why.empty()) return {std::nullopt, why};
  return loss(w_star, welfare_of(r), "W*");
}

bool nlopt_available() {
#if PLATOON_HAS_NLOPT
  return true;
#else
  return false;
#endif
}

InstanceBox::InstanceBox(const SearchConfig& config, int vehicles) : config_(&config), vehicles_(vehicles) {
  GeneratorOptions g;
  g.network = config.tree ? "paper" : config.network;
  g.nodes = config.nodes;
  g.vehicles = vehicles;
  g.seed = config.seed;
  g.window = config.window.min;
  g.kp = config.kp.min;
  g.kt = config.kt.min;
  base_ = generate_instance(g);
  if (config.tree) {
    // The generator's draw on the paper's tree gives the ids and models; the destinations
    // are drawn again, uniformly on the given tree's nodes other than its origin.
    base_.network = *config.tree;
    Rng rng(config.seed);
    for (Vehicle& v : base_.vehicles) {
      v.destination = 1 + static_cast<int>(rng.below(static_cast<std::uint64_t>(base_.network.node_count() - 1)));
    }
  }
  if (!config.destinations.empty()) {
    for (std::size_t k = 0; k < base_.vehicles.size(); ++k) {
      const std::string& name = config.destinations[k % config.destinations.size()];
      const int node = base_.network.find_node(name);
      if (node <= 0)
        throw InvalidInput(json_path("destinations", k % config.destinations.size()),
                           "\"" + name + "\" is not a node of the network other than its origin");
      base_.vehicles[k].destination = node;
    }
  }
  for (int k = 0; k < vehicles; ++k) {
    if (config.times.free()) {
      boxes_.push_back(config.times);
      names_.push_back("t" + std::to_string(k + 1));
    }
  }
  const std::pair<const VariableBox*, const char*> scalars[] = {
      {&config.window, "window"}, {&config.kp, "kp"}, {&config.kt, "kt"}};
  for (const auto& [box, name] : scalars) {
    if (box->free()) {
      boxes_.push_back(*box);
      names_.push_back(name);
    }
  }
  if (config.lengths.free()) {
    for (int e = 0; e < base_.network.edge_count(); ++e) {
      boxes_.push_back(config.lengths);
      names_.push_back("length " + base_.network.segment(e).from + "-" + base_.network.segment(e).to);
    }
  }
}

Instance InstanceBox::instance(const std::vector<double>& unit) const {
  const SearchConfig& c = *config_;
  Instance out = base_;
  std::size_t k = 0;
  const auto next = [&](const VariableBox& box) { return box.free() ? on_box(box, unit.at(k++)) : box.min; };
  std::vector<double> times;
  for (std::size_t i = 0; i < out.vehicles.size(); ++i) times.push_back(next(c.times));
  const double window = next(c.window);
  if (c.kp.free()) out.saving = std::make_shared<FollowerSaving>(next(c.kp));
  if (c.kt.free()) out.deviation = std::make_shared<LinearDeviation>(next(c.kt));
  if (c.lengths.free() || c.lengths.min > 0) {
    std::vector<RoadSegment> segments;
    for (int e = 0; e < out.network.edge_count(); ++e) {
      segments.push_back(out.network.segment(e));
      segments.back().length = next(c.lengths);
    }
    out.network = RoadTree::build(out.network.node_name(0), segments);
  }
  for (std::size_t i = 0; i < out.vehicles.size(); ++i) {
    out.vehicles[i].preferred = times[i];
    out.vehicles[i].earliest = times[i] - window;
    out.vehicles[i].latest = times[i] + window;
  }
  return out;
}

SearchConfig parse_search_config(const std::string& text) {
  const nlohmann::json doc = parse_strict_json(text);
  ObjectReader top(doc, "");
  SearchConfig c;
  if (top.optional_string("format", "platoon-search/1") != "platoon-search/1") {
    throw InvalidInput("format", "must be \"platoon-search/1\"");
  }
  c.name = top.optional_string("name", c.name);
  if (c.name.empty() || c.name.find_first_of("/\\,\n\"") != std::string::npos) {
    throw InvalidInput("name", "must be non-empty, without slashes, commas, quotes or line breaks");
  }
  if (const auto* net = top.optional("network"); net != nullptr && net->is_object()) {
    c.network = "given";
    c.tree = parse_network(*net);
  } else {
    c.network = top.optional_string("network", c.network);
    if (c.network != "paper" && c.network != "random") {
      throw InvalidInput("network", "unknown network \"" + c.network +
                                        "\" (expected paper, random or a tree {\"origin\", \"edges\"})");
    }
  }
  c.nodes = static_cast<int>(top.optional_integer("nodes", c.nodes, 2, 10000));
  c.seed = static_cast<std::uint64_t>(top.optional_integer("seed", 1, 0, (1LL << 62)));
  if (const auto* v = top.optional("vehicles")) {
    c.vehicles.clear();
    for (std::size_t k = 0; k < json_array(*v, "vehicles").size(); ++k) {
      const double n = json_number((*v)[k], json_path("vehicles", k), 1);
      if (n != std::floor(n) || n > 1000)
        throw InvalidInput(json_path("vehicles", k), "must be a whole number in [1, 1000]");
      c.vehicles.push_back(static_cast<int>(n));
    }
    if (c.vehicles.empty()) throw InvalidInput("vehicles", "needs at least one count");
    if (c.vehicles.size() > 100) throw InvalidInput("vehicles", "at most 100 counts");
  }
  if (const auto* v = top.optional("destinations")) {
    for (std::size_t k = 0; k < json_array(*v, "destinations").size(); ++k)
      c.destinations.push_back(json_string((*v)[k], json_path("destinations", k)));
    if (c.destinations.empty()) throw InvalidInput("destinations", "needs at least one node (or leave it out)");
  }
  if (const auto* v = top.optional("objectives")) {
    c.objectives.clear();
    for (std::size_t k = 0; k < json_array(*v, "objectives").size(); ++k) {
      const std::string at = json_path("objectives", k);
      c.objectives.push_back(parse_measure(json_string((*v)[k], at), at));
    }
    if (c.objectives.empty()) throw InvalidInput("objectives", "needs at least one objective");
  }
  if (const auto* v = top.optional("variables")) {
    ObjectReader vars(*v, "variables");
    if (const auto* b = vars.optional("times")) c.times = read_box(*b, vars.path_of("times"), -1e7);
    if (const auto* b = vars.optional("window")) c.window = read_box(*b, vars.path_of("window"), 0);
    if (const auto* b = vars.optional("kp")) c.kp = read_box(*b, vars.path_of("kp"), 0);
    if (const auto* b = vars.optional("kt")) c.kt = read_box(*b, vars.path_of("kt"), 0);
    if (const auto* b = vars.optional("lengths")) {
      c.lengths = read_box(*b, vars.path_of("lengths"), 0);
      if (!(c.lengths.min > 0)) throw InvalidInput("variables.lengths.min", "edge lengths must be > 0 metres");
    }
    vars.finish();
  }
  if (const auto* v = top.optional("algorithms")) {
    c.algorithms.clear();
    for (std::size_t k = 0; k < json_array(*v, "algorithms").size(); ++k) {
      const std::string at = json_path("algorithms", k);
      const std::string name = json_string((*v)[k], at);
      if (name != "random" && !contains(kGlobalAlgorithms, name)) {
        throw InvalidInput(at, "unknown algorithm \"" + name + "\" (known: " + join(kGlobalAlgorithms) + ", random)");
      }
      if (name != "random" && !nlopt_available()) {
        throw InvalidInput(at, name +
                                   " needs NLopt, and this build has none (PLATOON_WITH_NLOPT=OFF); only "
                                   "\"random\" is available");
      }
      if (contains(c.algorithms, name)) throw InvalidInput(at, "\"" + name + "\" is listed twice");
      c.algorithms.push_back(name);
    }
    if (c.algorithms.empty()) throw InvalidInput("algorithms", "needs at least one algorithm");
  } else if (!nlopt_available()) {
    c.algorithms = {"random"};
  }
  c.local = top.optional_string("local", c.local);
  if (!contains(kLocalAlgorithms, c.local)) {
    throw InvalidInput("local", "unknown local algorithm \"" + c.local + "\" (known: " + join(kLocalAlgorithms) + ")");
  }
  c.polish_share = top.optional_number("polish", c.polish_share, 0);
  if (c.polish_share >= 1) throw InvalidInput("polish", "must be a share of the budget in [0, 1)");
  c.evaluations = top.optional_integer("evaluations", c.evaluations, 1, 1'000'000'000);
  c.starts = static_cast<int>(top.optional_integer("starts", c.starts, 1, 10000));
  if (c.starts > c.evaluations) throw InvalidInput("starts", "more starts than evaluations");
  c.time_limit = top.optional_number("time-limit", c.time_limit, 0);
  c.solve_limits.time_seconds = top.optional_number("solve-time-limit", c.solve_limits.time_seconds, 0);
  top.finish();

  // Every box's corner must be a valid instance: checked now, before anything runs.
  for (std::size_t k = 0; k < c.vehicles.size(); ++k) {
    InstanceBox box(c, c.vehicles[k]);
    if (box.dimension() == 0) throw InvalidInput("variables", "no variable is free (give one a min below its max)");
    try {
      check_magnitudes(box.instance(std::vector<double>(static_cast<std::size_t>(box.dimension()), 1.0)));
    } catch (const InvalidInput& e) {
      throw InvalidInput("variables", "the box's largest instance is out of range: " + std::string(e.what()));
    }
  }
  return c;
}

nlohmann::ordered_json search_config_to_json(const SearchConfig& c) {
  nlohmann::ordered_json out;
  out["format"] = "platoon-search/1";
  out["name"] = c.name;
  if (c.tree) {
    nlohmann::ordered_json edges = nlohmann::ordered_json::array();
    for (int e = 0; e < c.tree->edge_count(); ++e) {
      const RoadSegment& seg = c.tree->segment(e);
      edges.push_back({{"from", seg.from}, {"to", seg.to}, {"length", seg.length}});
    }
    out["network"] = {{"origin", c.tree->node_name(c.tree->root())}, {"edges", edges}};
  } else {
    out["network"] = c.network;
  }
  if (c.network == "random") out["nodes"] = c.nodes;
  out["vehicles"] = c.vehicles;
  out["seed"] = c.seed;
  if (!c.destinations.empty()) out["destinations"] = c.destinations;
  std::vector<std::string> objectives;
  for (LossMeasure m : c.objectives) objectives.push_back(to_string(m));
  out["objectives"] = objectives;
  nlohmann::ordered_json vars;
  vars["times"] = box_json(c.times);
  vars["window"] = box_json(c.window);
  vars["kp"] = box_json(c.kp);
  vars["kt"] = box_json(c.kt);
  if (c.lengths.min > 0) vars["lengths"] = box_json(c.lengths);
  out["variables"] = vars;
  out["algorithms"] = c.algorithms;
  out["local"] = c.local;
  out["polish"] = c.polish_share;
  out["evaluations"] = c.evaluations;
  out["starts"] = c.starts;
  out["time-limit"] = c.time_limit;
  out["solve-time-limit"] = c.solve_limits.time_seconds;
  return out;
}

SearchRun search_one(const SearchConfig& config, const InstanceBox& box, LossMeasure objective,
                     const std::string& algorithm, const std::atomic<bool>* cancel) {
  std::vector<SearchRun> starts;
  starts.reserve(static_cast<std::size_t>(starts_of(config, algorithm)));
  for (int s = 0; s < starts_of(config, algorithm); ++s) {
    starts.push_back(search_start(config, box, objective, algorithm, start_budget(config, algorithm, s),
                                  start_seed(config, objective, box.vehicles(), algorithm, s), cancel));
  }
  return merge_starts(std::move(starts));
}

SearchOutcome run_search(const SearchConfig& config, const SearchRunOptions& options) {
  const auto began = std::chrono::steady_clock::now();
  std::map<int, InstanceBox> boxes;
  for (int n : config.vehicles) boxes.emplace(n, InstanceBox(config, n));
  // Work items are starts: (objective, N, algorithm) cells in output order, then start.
  struct Item {
    std::size_t cell;
    int start;
  };
  std::vector<Item> items;
  std::vector<std::tuple<LossMeasure, int, std::string>> cells;
  for (LossMeasure o : config.objectives) {
    for (int n : config.vehicles) {
      for (const std::string& a : config.algorithms) {
        for (int s = 0; s < starts_of(config, a); ++s) items.push_back({cells.size(), s});
        cells.emplace_back(o, n, a);
      }
    }
  }
  std::vector<std::vector<SearchRun>> starts;
  std::vector<int> left;
  for (const auto& cell : cells) {
    const int n = starts_of(config, std::get<2>(cell));
    starts.emplace_back(static_cast<std::size_t>(n));
    left.push_back(n);
  }
  std::atomic<std::size_t> next{0};
  std::atomic<bool> failed{false};
  std::exception_ptr failure;
  std::mutex mutex;
  const auto work = [&] {
    for (;;) {
      const std::size_t k = next.fetch_add(1);
      if (k >= items.size() || failed.load() || (options.cancel != nullptr && options.cancel->load())) return;
      const auto& [objective, n, algorithm] = cells[items[k].cell];
      try {
        const int start = items[k].start;
        starts[items[k].cell][static_cast<std::size_t>(start)] =
            search_start(config, boxes.at(n), objective, algorithm, start_budget(config, algorithm, start),
                         start_seed(config, objective, n, algorithm, start), options.cancel);
      } catch (...) {
        const std::lock_guard lock(mutex);
        if (!failure) failure = std::current_exception();
        failed = true;
        return;
      }
      const std::lock_guard lock(mutex);
      if (--left[items[k].cell] == 0 && options.log != nullptr) {
        const SearchRun run = merge_starts(starts[items[k].cell]);
        *options.log << "platoon search-worst: " << to_string(objective) << " N=" << n << " " << algorithm << ": "
                     << (run.found ? number(run.best) : "no value") << " after " << run.evaluations << " evaluations\n";
      }
    }
  };
  const int threads = options.threads > 0 ? options.threads : usable_cores();
  std::vector<std::thread> pool;
  pool.reserve(static_cast<std::size_t>(threads));
  for (int t = 0; t < threads; ++t) pool.emplace_back(work);
  for (std::thread& t : pool) t.join();
  if (failure) std::rethrow_exception(failure);

  SearchOutcome outcome;
  outcome.interrupted = options.cancel != nullptr && options.cancel->load();
  for (std::vector<SearchRun>& s : starts) outcome.runs.push_back(merge_starts(std::move(s)));
  if (!outcome.interrupted) write_outputs(config, outcome.runs, options.output_dir, boxes);
  outcome.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - began).count();
  return outcome;
}

}  // namespace platoon
