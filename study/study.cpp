#include "study/study.hpp"

#include <algorithm>
#include <cctype>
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
#include "solvers/report_format.hpp"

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
                                                "bound"};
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
      if (entry.is_regular_file() && extension == ".json") out.push_back({0, 0, 0, entry.path().string()});
    }
    std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.file < b.file; });
    if (out.empty()) throw InvalidInput("--instances", "no .json files in " + c.instances_dir);
    return checked_files(c, std::move(out));
  }
  for (int n : c.vehicles) {
    for (double alpha : c.alphas) {
      for (int k = 0; k < c.seeds; ++k) out.push_back({n, alpha, c.first_seed + static_cast<std::uint64_t>(k), ""});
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
  bool reused = false;  ///< kept from an earlier run, not solved by this one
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
  cells["instance"] = game.instance().name;
  cells["N"] = std::to_string(game.vehicle_count());
  cells["alpha"] = spec.file.empty() ? number(spec.alpha) : "";
  cells["seed"] = spec.file.empty() ? std::to_string(spec.seed) : "";
  cells["group"] = spec.file.empty() ? "" : file_group(game.instance().name);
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
  Row row{{}, r.status, r.stop};
  for (std::size_t k = 0; k < columns.size(); ++k) row.line += (k ? "," : "") + cells[columns[k]];
  return row;
}

std::string header_line(const std::vector<std::string>& columns) {
  std::string out;
  for (const std::string& c : columns) out += (out.empty() ? "" : ",") + c;
  return out;
}

/// evolution.csv: the profile after each move of Algorithm 1 on the convergence example.
void write_evolution(const StudyConfig& c, const fs::path& dir) {
  if (c.example_vehicles <= 0) return;
  // The study's own network and models, so the example is one of its instances.
  const Game game(make_instance(c, {c.example_vehicles, c.example_alpha, c.example_seed, ""}));
  Options options;
  options.trace = true;
  const Result r = require_solver("best-response", "example").solve(game, options, Hooks{});
  std::ostringstream out;
  out << "step,round,vehicle,departure\n";
  Profile s = game.preferred_profile();
  auto dump = [&](std::size_t step, int round) {
    for (int i = 0; i < game.vehicle_count(); ++i) {
      out << step << "," << round << "," << game.vehicle(i).id << ","
          << number(game.slot_time(s[static_cast<std::size_t>(i)])) << "\n";
    }
  };
  dump(0, 0);
  for (std::size_t k = 0; k < r.trace.size(); ++k) {
    s[static_cast<std::size_t>(r.trace[k].vehicle)] = r.trace[k].to;
    dump(k + 1, r.trace[k].round);
  }
  write_atomically((dir / "evolution.csv").string(), out.str());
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

/// The complete rows of an earlier run of the same study in `dir` (by item, in file order;
/// a half-written last line is dropped), or none when there is no earlier run. Refuses a
/// directory that holds another study.
std::vector<std::string> earlier_rows(const fs::path& dir, const std::string& config, const std::string& header,
                                      std::size_t total) {
  const fs::path runs = dir / "runs.csv";
  if (!fs::exists(runs)) return {};
  std::ifstream old_config(dir / "config.json");
  std::stringstream buffer;
  buffer << old_config.rdbuf();
  if (buffer.str() != config) {
    throw InvalidInput(dir.string(),
                       "holds results of a different study (config.json differs); choose another --output");
  }
  std::ifstream in(runs, std::ios::binary);
  std::string line;
  if (!std::getline(in, line) || line != header) {
    throw InvalidInput(runs.string(), "has an unexpected header (written by another version of the program?)");
  }
  std::vector<std::string> rows;
  while (std::getline(in, line)) {
    if (in.eof()) break;  // no line end: cut short while it was written
    rows.push_back(line);
  }
  if (rows.size() > total) throw InvalidInput(runs.string(), "has more rows than the study");
  return rows;
}

/// The rows of items [first, total) solved by `threads` workers and written to `out` in
/// item order as they land. Stops early on Ctrl-C or when a worker fails; the failure is
/// rethrown here, as it was thrown.
class RowPool {
 public:
  RowPool(const StudyConfig& c, const std::vector<std::string>& columns, const std::vector<InstanceSpec>& instances,
          const StudyRun& run)
      : c_(c),
        columns_(columns),
        instances_(instances),
        run_(run),
        total_(instances.size() * c.solvers.size()),
        rows_(total_),
        ready_(total_, 0) {}

  /// Keeps an earlier row for `item` instead of solving it again.
  void reuse(std::size_t item, std::string line) {
    rows_[item].line = std::move(line);
    rows_[item].reused = true;
    ready_[item] = 1;
  }

  /// Runs every item not reused; returns how many rows the file holds at the end.
  std::size_t run(std::ofstream& out, StudyOutcome& outcome) {
    const std::size_t first = 0;
    next_ = first;
    const int threads =
        run_.threads > 0 ? run_.threads : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
    std::vector<std::thread> pool;
    pool.reserve(static_cast<std::size_t>(threads));
    for (int t = 0; t < threads; ++t) pool.emplace_back([this] { work(); });
    ProgressBar bar(run_.progress, total_, first);
    std::size_t written = first;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      while (written < total_) {
        cv_.wait_for(lock, std::chrono::milliseconds(200), [&] { return ready_[written] || stop_.load(); });
        // Rows go out in item order, so the file is the same whatever the thread count.
        written = drain(written, out, outcome);
        if (run_.cancel && run_.cancel->load()) stop_ = true;
        if (stop_.load() && !ready_[std::min(written, total_ - 1)]) break;
        lock.unlock();
        bar.update(written);
        lock.lock();
      }
    }
    // Items in flight may still land cleanly: give them the chance before stopping.
    for (auto& t : pool) t.join();
    written = drain(written, out, outcome);
    bar.finish();
    if (failure_) std::rethrow_exception(failure_);
    return written;
  }

 private:
  std::size_t drain(std::size_t written, std::ofstream& out, StudyOutcome& outcome) {
    while (written < total_ && ready_[written]) {
      out << rows_[written].line << "\n";
      out.flush();
      if (!rows_[written].reused && rows_[written].status == Status::limit_reached) ++outcome.limit_rows;
      std::string().swap(rows_[written].line);
      ++written;
    }
    return written;
  }

  void work() {
    std::unique_ptr<Game> game;
    std::size_t game_instance = ~std::size_t{0};
    for (;;) {
      const std::size_t item = next_.fetch_add(1);
      if (item >= total_ || stop_.load()) break;
      if (ready_[item]) continue;  // reused: set before the workers started
      const std::size_t which = item / c_.solvers.size();
      Row row;
      bool keep = true;
      try {
        if (which != game_instance) {
          game = std::make_unique<Game>(make_instance(c_, instances_[which]));
          game_instance = which;
        }
        row = solve_row(c_, columns_, instances_[which], *game, c_.solvers[item % c_.solvers.size()], run_.cancel);
        // A solve cut short by Ctrl-C is not a result: it is redone when the study resumes.
        keep = row.stop != StopReason::cancelled;
      } catch (...) {
        std::lock_guard<std::mutex> lock(mutex_);
        if (!failure_) failure_ = std::current_exception();
        keep = false;
      }
      std::lock_guard<std::mutex> lock(mutex_);
      if (!keep || (run_.cancel && run_.cancel->load())) {
        stop_ = true;
      } else {
        rows_[item] = std::move(row);
        ready_[item] = 1;
      }
      cv_.notify_all();
    }
    std::lock_guard<std::mutex> lock(mutex_);
    cv_.notify_all();
  }

  const StudyConfig& c_;
  const std::vector<std::string>& columns_;
  const std::vector<InstanceSpec>& instances_;
  const StudyRun& run_;
  const std::size_t total_;
  std::vector<Row> rows_;
  std::vector<char> ready_;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::atomic<std::size_t> next_{0};
  std::atomic<bool> stop_{false};
  std::exception_ptr failure_;
};

/// Keeps each earlier row whose provenance matches what this run would write: the same
/// program and the same fingerprint (instance content, solver, options, limits).
void reuse_earlier_rows(const StudyConfig& c, const std::vector<std::string>& columns,
                        const std::vector<InstanceSpec>& instances, const std::vector<std::string>& rows, RowPool& pool,
                        StudyOutcome& outcome) {
  const auto at = [&](const char* name) {
    return static_cast<std::size_t>(std::find(columns.begin(), columns.end(), name) - columns.begin());
  };
  const std::size_t fingerprint = at("fingerprint"), program = at("program");
  std::size_t built = ~std::size_t{0};
  std::unique_ptr<Instance> instance;
  for (std::size_t item = 0; item < rows.size(); ++item) {
    const std::vector<std::string> cells = csv_cells(rows[item]);
    if (cells.size() != columns.size() || cells[program] != program_version()) {
      ++outcome.reprogrammed;
      continue;
    }
    const std::size_t which = item / c.solvers.size();
    if (which != built) {
      instance = std::make_unique<Instance>(make_instance(c, instances[which]));
      built = which;
    }
    if (cells[fingerprint] != row_fingerprint(c, *instance, c.solvers[item % c.solvers.size()])) {
      ++outcome.changed;
      continue;
    }
    pool.reuse(item, rows[item]);
    ++outcome.resumed;
  }
}

/// Refuses, before anything is built or written, a study whose row count alone is absurd.
void check_planned_rows(const StudyConfig& c) {
  if (!c.instances_dir.empty() || c.force) return;
  const double planned = static_cast<double>(c.vehicles.size()) * static_cast<double>(c.alphas.size()) * c.seeds *
                         static_cast<double>(c.solvers.size());
  if (planned > kMaxEstimatedRows) {
    throw InvalidInput("study", number(planned) + " rows is more than " + number(kMaxEstimatedRows) +
                                    "; set \"force\": true in the config to run it anyway");
  }
}

}  // namespace

std::vector<std::string> csv_cells(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  std::istringstream in(line);
  while (std::getline(in, cell, ',')) out.push_back(cell);
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

const std::string& program_version() {
  static const std::string version = [] {
    std::ifstream in("/proc/self/exe", std::ios::binary);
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
  columns.insert(columns.end(), kBackColumns.begin(), kBackColumns.end());
  return columns;
}

void write_atomically(const std::string& path, const std::string& text) {
  const std::string temp = path + ".tmp";
  {
    std::ofstream out(temp, std::ios::binary | std::ios::trunc);
    out << text;
    if (!out) throw InvalidInput(path, "cannot write the file");
  }
  fs::rename(temp, path);
}

StudyOutcome run_study(const StudyConfig& c, const StudyRun& run) {
  const auto start = std::chrono::steady_clock::now();
  check_planned_rows(c);
  const std::vector<InstanceSpec> instances = study_instances(c);
  const std::vector<std::string> columns = runs_columns(c);
  const std::size_t total = instances.size() * c.solvers.size();

  const fs::path dir(run.output_dir);
  fs::create_directories(dir);
  const fs::path marker = dir / "INCOMPLETE";
  StudyOutcome outcome;
  const std::string config = config_fingerprint(c);
  const std::string header = header_line(columns);
  RowPool pool(c, columns, instances, run);
  reuse_earlier_rows(c, columns, instances, earlier_rows(dir, config, header, total), pool, outcome);
  write_atomically((dir / "config.json").string(), config);
  std::ofstream(marker) << "this study is not finished: rerun the same command to resume\n";
  for (const char* stale : {"summary.csv", "summary.md"}) fs::remove(dir / stale);

  // Written afresh: kept rows land again in item order as soon as the rows before them.
  std::ofstream out(dir / "runs.csv", std::ios::binary | std::ios::trunc);
  out << header << "\n";
  outcome.rows = pool.run(out, outcome);
  out.close();
  outcome.interrupted = outcome.rows < total;
  if (!outcome.interrupted) {
    write_summaries(dir.string());
    // The convergence example belongs to generated studies: instance files have their own.
    if (c.instances_dir.empty()) write_evolution(c, dir);
    fs::remove(marker);
  }
  outcome.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return outcome;
}

}  // namespace platoon
