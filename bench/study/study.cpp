#include "bench/study/study.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <sstream>
#include <thread>

#include "model/errors.hpp"
#include "model/evaluation.hpp"
#include "model/generator.hpp"
#include "model/json_reader.hpp"
#include "solvers/registry.hpp"

namespace platoon {
namespace fs = std::filesystem;
namespace {

constexpr double kMaxEstimatedRows = 5e6;

std::string number(double x) {
  char buffer[40];
  std::snprintf(buffer, sizeof buffer, "%.17g", x);
  return buffer;
}
std::string optional_number(const std::optional<double>& x) { return x ? number(*x) : ""; }

/// One instance of the study: generated from (N, alpha, seed) or read from a file.
struct InstanceSpec {
  int vehicles = 0;
  double alpha = 0;
  std::uint64_t seed = 0;
  std::string file;
};

Instance make_instance(const StudyConfig& c, const InstanceSpec& spec) {
  if (!spec.file.empty()) return load_instance(spec.file);
  GeneratorOptions o;
  o.network = c.network;
  o.nodes = c.nodes;
  o.vehicles = spec.vehicles;
  o.alpha = spec.alpha;
  o.window = c.window;
  o.seed = spec.seed;
  Instance instance = generate_instance(o);
  instance.saving = c.saving;
  instance.deviation = c.deviation;
  return instance;
}

std::vector<InstanceSpec> study_instances(const StudyConfig& c) {
  std::vector<InstanceSpec> out;
  if (!c.instances_dir.empty()) {
    if (!fs::is_directory(c.instances_dir)) throw InvalidInput("--instances", c.instances_dir + " is not a directory");
    for (const auto& entry : fs::directory_iterator(c.instances_dir)) {
      if (entry.is_regular_file() && entry.path().extension() == ".json") out.push_back({0, 0, 0, entry.path().string()});
    }
    std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.file < b.file; });
    if (out.empty()) throw InvalidInput("--instances", "no .json files in " + c.instances_dir);
    return out;
  }
  for (int n : c.vehicles) {
    for (double alpha : c.alphas) {
      for (int k = 0; k < c.seeds; ++k) out.push_back({n, alpha, c.first_seed + static_cast<std::uint64_t>(k), ""});
    }
  }
  return out;
}

/// The canonical form of a config, stored beside the results to make resuming safe.
std::string config_fingerprint(const StudyConfig& c) {
  nlohmann::ordered_json j;
  j["name"] = c.name;
  j["network"] = c.network;
  j["nodes"] = c.nodes;
  j["vehicles"] = c.vehicles;
  j["alphas"] = c.alphas;
  j["first_seed"] = c.first_seed;
  j["seeds"] = c.seeds;
  j["window"] = c.window;
  j["saving"] = c.saving->to_json();
  j["deviation"] = c.deviation->to_json();
  j["solvers"] = c.solvers;
  j["limits"] = {{"time_seconds", c.limits.time_seconds}, {"nodes", c.limits.nodes}, {"memory_bytes", c.limits.memory_bytes}};
  j["instances"] = c.instances_dir;
  return j.dump(2) + "\n";
}

/// One finished row of runs.csv, without its line end.
std::string solve_row(const StudyConfig& c, const InstanceSpec& spec, const Game& game, const SolverEntry& solver,
                      const std::atomic<bool>* cancel, bool& interrupted) {
  Options options;
  options.limits = c.limits;
  Hooks hooks;
  hooks.cancel = cancel;
  const Result r = solver.solve(game, options, hooks);
  // A stopped solve while Ctrl-C is set was cut short by it, not by the study's limits.
  interrupted = r.status == Status::limit_reached && cancel != nullptr && cancel->load();
  const Evaluation ev = evaluate(game, r.profile);
  std::vector<std::string> cells;
  cells.push_back(game.instance().name);
  cells.push_back(std::to_string(game.vehicle_count()));
  cells.push_back(spec.file.empty() ? number(spec.alpha) : "");
  cells.push_back(spec.file.empty() ? std::to_string(spec.seed) : "");
  cells.push_back(solver.name);
  cells.push_back(to_string(r.status));
  cells.push_back(number(ev.welfare));
  cells.push_back(number(ev.fuel_saving));
  cells.push_back(number(ev.deviation_cost));
  cells.push_back(number(ev.potential));
  cells.push_back(number(ev.non_platooning_share));
  cells.push_back(std::to_string(ev.platoons.size()));
  if (r.equilibria) {
    const Evaluation worst = evaluate(game, r.equilibria->worst.empty() ? r.profile : r.equilibria->worst);
    cells.push_back(number(r.equilibria->count));
    cells.push_back(optional_number(r.equilibria->price_of_anarchy));
    cells.push_back(optional_number(r.equilibria->price_of_stability));
    cells.push_back(number(worst.welfare));
    cells.push_back(number(worst.fuel_saving));
    cells.push_back(number(worst.non_platooning_share));
  } else {
    cells.insert(cells.end(), 6, "");
  }
  cells.push_back(number(r.stats.seconds));
  cells.push_back(std::to_string(r.stats.rounds));
  cells.push_back(std::to_string(r.stats.moves));
  cells.push_back(std::to_string(r.stats.nodes));
  std::string departures;
  for (int i = 0; i < game.vehicle_count(); ++i) {
    departures += (i ? " " : "") + number(game.slot_time(r.profile[static_cast<std::size_t>(i)]));
  }
  cells.push_back(departures);
  std::string line;
  for (std::size_t k = 0; k < cells.size(); ++k) line += (k ? "," : "") + cells[k];
  return line;
}

std::string header_line() {
  std::string out;
  for (const std::string& c : runs_columns()) out += (out.empty() ? "" : ",") + c;
  return out;
}

/// Splits a runs.csv line (no field holds a comma).
std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  std::istringstream in(line);
  while (std::getline(in, cell, ',')) out.push_back(cell);
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

/// Two-sided 95% Student t quantile for `df` degrees of freedom.
double t95(std::size_t df) {
  static const double table[] = {0, 12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228,
                                 2.201, 2.179, 2.160, 2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086,
                                 2.080, 2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048, 2.045, 2.042};
  if (df == 0) return 0;
  if (df <= 30) return table[df];
  if (df <= 60) return 2.000;
  if (df <= 120) return 1.980;
  return 1.960;
}

void write_atomically(const fs::path& path, const std::string& text) {
  const fs::path temp = path.string() + ".tmp";
  {
    std::ofstream out(temp, std::ios::binary | std::ios::trunc);
    out << text;
    if (!out) throw InvalidInput(path.string(), "cannot write the file");
  }
  fs::rename(temp, path);
}

/// summary.csv and summary.md: per (N, alpha, solver), mean and 95% CI of each figure.
void write_summaries(const fs::path& dir) {
  std::ifstream in(dir / "runs.csv");
  std::string line;
  std::getline(in, line);
  const std::vector<std::string>& columns = runs_columns();
  auto column = [&](const char* name) {
    return static_cast<std::size_t>(std::find(columns.begin(), columns.end(), name) - columns.begin());
  };
  const std::vector<const char*> figures = {"welfare", "fuel_saving", "deviation_cost", "potential",
                                            "non_platooning_share", "equilibrium_count", "poa", "pos",
                                            "worst_welfare", "worst_fuel_saving", "worst_non_platooning_share",
                                            "seconds"};
  struct Group {
    std::size_t rows = 0, limit_rows = 0;
    std::vector<std::vector<double>> values;
  };
  std::map<std::tuple<int, double, std::string>, Group> groups;  // keyed by N, alpha, solver
  std::vector<std::tuple<int, double, std::string>> order;
  while (std::getline(in, line)) {
    const auto cells = split(line);
    if (cells.size() != columns.size()) continue;
    const double alpha = cells[column("alpha")].empty() ? std::nan("") : std::stod(cells[column("alpha")]);
    auto key = std::make_tuple(std::stoi(cells[column("N")]), std::isnan(alpha) ? -1.0 : alpha, cells[column("solver")]);
    auto [it, fresh] = groups.try_emplace(key);
    if (fresh) {
      order.push_back(key);
      it->second.values.resize(figures.size());
    }
    Group& g = it->second;
    ++g.rows;
    if (cells[column("status")] == "limit-reached") ++g.limit_rows;
    for (std::size_t f = 0; f < figures.size(); ++f) {
      const std::string& cell = cells[column(figures[f])];
      if (!cell.empty()) g.values[f].push_back(std::stod(cell));
    }
  }
  // Stable: within one N and alpha, solvers keep the order of the rows (the config's).
  std::stable_sort(order.begin(), order.end(), [](const auto& a, const auto& b) {
    if (std::get<0>(a) != std::get<0>(b)) return std::get<0>(a) < std::get<0>(b);
    return std::get<1>(a) < std::get<1>(b);
  });
  std::ostringstream csv, md;
  csv << "N,alpha,solver,rows,limit_reached";
  for (const char* f : figures) csv << "," << f << "_mean," << f << "_ci95";
  csv << "\n";
  md << "| N | alpha | solver | rows | limit | fuel saving | non-platooning | welfare | PoA | PoS | seconds |\n"
     << "|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& key : order) {
    const Group& g = groups.at(key);
    const std::string alpha = std::get<1>(key) < 0 ? "" : number(std::get<1>(key));
    csv << std::get<0>(key) << "," << alpha << "," << std::get<2>(key) << "," << g.rows << "," << g.limit_rows;
    std::vector<std::pair<double, double>> stats;
    for (const auto& v : g.values) {
      if (v.empty()) {
        csv << ",,";
        stats.emplace_back(std::nan(""), std::nan(""));
        continue;
      }
      double mean = 0;
      for (double x : v) mean += x;
      mean /= static_cast<double>(v.size());
      double var = 0;
      for (double x : v) var += (x - mean) * (x - mean);
      const double sd = v.size() > 1 ? std::sqrt(var / static_cast<double>(v.size() - 1)) : 0;
      const double ci = t95(v.size() - 1) * sd / std::sqrt(static_cast<double>(v.size()));
      csv << "," << number(mean) << "," << number(ci);
      stats.emplace_back(mean, ci);
    }
    csv << "\n";
    auto cell = [&](std::size_t f, int digits) {
      if (std::isnan(stats[f].first)) return std::string("–");
      char buffer[64];
      std::snprintf(buffer, sizeof buffer, "%.*f ± %.*f", digits, stats[f].first, digits, stats[f].second);
      return std::string(buffer);
    };
    md << "| " << std::get<0>(key) << " | " << alpha << " | " << std::get<2>(key) << " | " << g.rows << " | "
       << g.limit_rows << " | " << cell(1, 2) << " | " << cell(4, 3) << " | " << cell(0, 2) << " | " << cell(6, 3)
       << " | " << cell(7, 3) << " | " << cell(11, 5) << " |\n";
  }
  write_atomically(dir / "summary.csv", csv.str());
  write_atomically(dir / "summary.md", "# Study summary\n\nMean ± 95% confidence half-width (Student t) per group.\n\n" + md.str());
}

/// evolution.csv: the profile after each move of Algorithm 1 on the convergence example.
void write_evolution(const StudyConfig& c, const fs::path& dir) {
  if (c.example_vehicles <= 0) return;
  GeneratorOptions o;
  o.vehicles = c.example_vehicles;
  o.alpha = c.example_alpha;
  o.seed = c.example_seed;
  o.window = c.window;
  const Game game(generate_instance(o));
  Options options;
  options.trace = true;
  const Result r = find_solver("best-response")->solve(game, options, Hooks{});
  std::ostringstream out;
  out << "step,round,vehicle,departure\n";
  Profile s = game.preferred_profile();
  auto dump = [&](std::size_t step, int round) {
    for (int i = 0; i < game.vehicle_count(); ++i) {
      out << step << "," << round << "," << game.vehicle(i).id << "," << number(game.slot_time(s[static_cast<std::size_t>(i)])) << "\n";
    }
  };
  dump(0, 0);
  for (std::size_t k = 0; k < r.trace.size(); ++k) {
    s[static_cast<std::size_t>(r.trace[k].vehicle)] = r.trace[k].to;
    dump(k + 1, r.trace[k].round);
  }
  write_atomically(dir / "evolution.csv", out.str());
}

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

}  // namespace

StudyConfig::StudyConfig()
    : saving(std::make_shared<FollowerSaving>(5e-5)), deviation(std::make_shared<LinearDeviation>(1.5e-2)) {
  for (int a = 0; a <= 1500; a += 100) alphas.push_back(a);
  limits.time_seconds = 60;
}

const std::vector<std::string>& runs_columns() {
  static const std::vector<std::string> columns = {
      "instance", "N", "alpha", "seed", "solver", "status", "welfare", "fuel_saving", "deviation_cost", "potential",
      "non_platooning_share", "platoons", "equilibrium_count", "poa", "pos", "worst_welfare", "worst_fuel_saving",
      "worst_non_platooning_share", "seconds", "rounds", "moves", "nodes", "departures"};
  return columns;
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
  c.nodes = static_cast<int>(top.optional_integer("nodes", c.nodes, 2, 10'000'000));
  if (const auto* v = top.optional("vehicles")) {
    c.vehicles.clear();
    for (std::size_t k = 0; k < json_array(*v, "vehicles").size(); ++k) {
      const double n = json_number((*v)[k], json_path("vehicles", k), 1);
      if (n != std::floor(n) || n > 5'000'000) throw InvalidInput(json_path("vehicles", k), "must be a whole number in [1, 5000000]");
      c.vehicles.push_back(static_cast<int>(n));
    }
    if (c.vehicles.empty()) throw InvalidInput("vehicles", "needs at least one count");
  }
  if (const auto* v = top.optional("alphas")) {
    c.alphas.clear();
    if (v->is_object()) {
      ObjectReader range(*v, "alphas");
      const double from = range.required_number("from", 0);
      const double to = range.required_number("to", from);
      const double step = range.required_number("step", 1e-9);
      range.finish();
      if ((to - from) / step > 1e6) throw InvalidInput("alphas", "more than a million values");
      for (double a = from; a <= to + 1e-9 * step; a += step) c.alphas.push_back(a);
    } else {
      for (std::size_t k = 0; k < json_array(*v, "alphas").size(); ++k) c.alphas.push_back(json_number((*v)[k], json_path("alphas", k), 0));
    }
    if (c.alphas.empty()) throw InvalidInput("alphas", "needs at least one value");
  }
  c.first_seed = static_cast<std::uint64_t>(top.optional_integer("first_seed", 1, 0, std::int64_t{1} << 53));
  c.seeds = static_cast<int>(top.optional_integer("seeds", c.seeds, 1, 10'000'000));
  c.window = top.optional_number("window", c.window, 0);
  // The instance reader knows the models: read them through a minimal instance.
  auto read_models = [](const nlohmann::json& saving, const nlohmann::json& deviation) {
    const nlohmann::json probe = {
        {"format", "platoon-instance/1"},
        {"network", {{"origin", "a"}, {"edges", {{{"from", "a"}, {"to", "b"}, {"length", 1}}}}}},
        {"saving", saving},
        {"deviation", deviation},
        {"vehicles", {{{"id", "1"}, {"destination", "b"}, {"preferred", 0}, {"window", {0, 0}}}}}};
    return parse_instance(probe.dump(), "probe");
  };
  const auto* saving = top.optional("saving");
  const auto* deviation = top.optional("deviation");
  if (saving || deviation) {
    const Instance models = read_models(saving ? *saving : nlohmann::json(c.saving->to_json()),
                                        deviation ? *deviation : nlohmann::json(c.deviation->to_json()));
    c.saving = models.saving;
    c.deviation = models.deviation;
  }
  if (const auto* v = top.optional("solvers")) {
    c.solvers.clear();
    for (std::size_t k = 0; k < json_array(*v, "solvers").size(); ++k) {
      const std::string name = json_string((*v)[k], json_path("solvers", k));
      if (!find_solver(name)) throw InvalidInput(json_path("solvers", k), "unknown solver \"" + name + "\" (known: " + solver_names() + ")");
      c.solvers.push_back(name);
    }
    if (c.solvers.empty()) throw InvalidInput("solvers", "needs at least one solver");
  }
  if (const auto* v = top.optional("limits")) {
    ObjectReader limits(*v, "limits");
    c.limits.time_seconds = limits.optional_number("time_seconds", c.limits.time_seconds, 0);
    c.limits.nodes = limits.optional_integer("nodes", 0, 0, std::int64_t{1} << 62);
    c.limits.memory_bytes = static_cast<std::size_t>(limits.optional_number("memory_mib", 4096, 1) * 1024 * 1024);
    limits.finish();
  }
  if (const auto* v = top.optional("example")) {
    ObjectReader ex(*v, "example");
    c.example_vehicles = static_cast<int>(ex.optional_integer("vehicles", c.example_vehicles, 0, 1000));
    c.example_alpha = ex.optional_number("alpha", c.example_alpha, 0);
    c.example_seed = static_cast<std::uint64_t>(ex.optional_integer("seed", 1854, 0, std::int64_t{1} << 53));
    ex.finish();
  }
  c.force = top.optional_bool("force", false);
  top.finish();
  return c;
}

StudyOutcome run_study(const StudyConfig& c, const StudyRun& run) {
  const auto start = std::chrono::steady_clock::now();
  std::vector<const SolverEntry*> solvers;
  for (const std::string& name : c.solvers) {
    const SolverEntry* s = find_solver(name);
    if (!s) throw InvalidInput("solvers", "unknown solver \"" + name + "\"");
    solvers.push_back(s);
  }
  // Checked before anything is built or written: the count alone can be absurd.
  const double planned = c.instances_dir.empty() ? static_cast<double>(c.vehicles.size()) * static_cast<double>(c.alphas.size()) *
                                                       c.seeds * static_cast<double>(solvers.size())
                                                 : 0.0;
  if (!c.force && planned > kMaxEstimatedRows) {
    throw InvalidInput("study", number(planned) + " rows is more than " + number(kMaxEstimatedRows) +
                                    "; set \"force\": true in the config to run it anyway");
  }
  const std::vector<InstanceSpec> instances = study_instances(c);
  const std::size_t total = instances.size() * solvers.size();

  const fs::path dir(run.output_dir);
  fs::create_directories(dir);
  const fs::path runs = dir / "runs.csv";
  const fs::path marker = dir / "INCOMPLETE";
  const std::string fingerprint = config_fingerprint(c);
  StudyOutcome outcome;

  // Resume: keep the complete rows of an earlier run of the same study.
  if (fs::exists(runs)) {
    std::ifstream old_config(dir / "config.json");
    std::stringstream buffer;
    buffer << old_config.rdbuf();
    if (buffer.str() != fingerprint) {
      throw InvalidInput(run.output_dir, "holds results of a different study (config.json differs); choose another --output");
    }
    std::ifstream in(runs, std::ios::binary);
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const auto last_newline = text.rfind('\n');
    text = last_newline == std::string::npos ? std::string() : text.substr(0, last_newline + 1);
    if (text.rfind(header_line() + "\n", 0) != 0) throw InvalidInput(runs.string(), "has an unexpected header");
    outcome.resumed = static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n')) - 1;
    if (outcome.resumed > total) throw InvalidInput(runs.string(), "has more rows than the study");
    std::ofstream(runs, std::ios::binary | std::ios::trunc) << text;  // drop a half-written last line
  } else {
    write_atomically(dir / "config.json", fingerprint);
    std::ofstream(runs, std::ios::binary) << header_line() << "\n";
  }
  std::ofstream(marker) << "this study is not finished: rerun the same command to resume\n";
  for (const char* stale : {"summary.csv", "summary.md"}) fs::remove(dir / stale);

  std::ofstream out(runs, std::ios::binary | std::ios::app);
  std::vector<std::string> rows(total);
  std::vector<char> ready(total, 0);
  std::mutex mutex;
  std::condition_variable cv;
  std::atomic<std::size_t> next{outcome.resumed};
  std::atomic<bool> stop{false};
  std::string failure;

  auto worker = [&]() {
    const Game* game = nullptr;
    std::unique_ptr<Game> owned;
    std::size_t owned_instance = ~std::size_t{0};
    for (;;) {
      const std::size_t item = next.fetch_add(1);
      if (item >= total || stop.load()) break;
      const std::size_t which = item / solvers.size();
      std::string row;
      bool interrupted = false;
      try {
        if (which != owned_instance) {
          owned = std::make_unique<Game>(make_instance(c, instances[which]));
          owned_instance = which;
        }
        game = owned.get();
        row = solve_row(c, instances[which], *game, *solvers[item % solvers.size()], run.cancel, interrupted);
      } catch (const std::exception& e) {
        std::lock_guard<std::mutex> lock(mutex);
        if (failure.empty()) failure = e.what();
        stop = true;
        interrupted = true;
      }
      std::lock_guard<std::mutex> lock(mutex);
      if (interrupted || (run.cancel && run.cancel->load())) {
        stop = true;
      } else {
        rows[item] = std::move(row);
        ready[item] = 1;
      }
      cv.notify_all();
    }
    std::lock_guard<std::mutex> lock(mutex);
    cv.notify_all();
  };

  const int threads = run.threads > 0 ? run.threads : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  std::vector<std::thread> pool;
  pool.reserve(static_cast<std::size_t>(threads));
  for (int t = 0; t < threads; ++t) pool.emplace_back(worker);

  ProgressBar bar(run.progress, total, outcome.resumed);
  std::size_t written = outcome.resumed;
  {
    std::unique_lock<std::mutex> lock(mutex);
    while (written < total) {
      cv.wait_for(lock, std::chrono::milliseconds(200), [&] { return ready[written] || stop.load(); });
      // Rows go out in item order, so the file is the same whatever the thread count.
      while (written < total && ready[written]) {
        out << rows[written] << "\n";
        out.flush();
        if (rows[written].find(",limit-reached,") != std::string::npos) ++outcome.limit_rows;
        std::string().swap(rows[written]);
        ++written;
      }
      if (run.cancel && run.cancel->load()) stop = true;
      if (stop.load() && !ready[std::min(written, total - 1)]) {
        // Give in-flight items the chance to land if they finished cleanly.
        lock.unlock();
        for (auto& t : pool) {
          if (t.joinable()) t.join();
        }
        lock.lock();
        while (written < total && ready[written]) {
          out << rows[written] << "\n";
          ++written;
        }
        out.flush();
        break;
      }
      lock.unlock();
      bar.update(written);
      lock.lock();
    }
  }
  for (auto& t : pool) {
    if (t.joinable()) t.join();
  }
  bar.finish();
  out.close();
  if (!failure.empty()) throw InvalidInput("study", failure);
  outcome.rows = written;
  outcome.interrupted = written < total;
  if (!outcome.interrupted) {
    write_summaries(dir);
    write_evolution(c, dir);
    fs::remove(marker);
  }
  outcome.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return outcome;
}

}  // namespace platoon
