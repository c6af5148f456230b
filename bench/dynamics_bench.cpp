#include <algorithm>
// Benchmarks of the dynamics: best response on 100,000 vehicles, the speed-up of the
// incremental best response over the from-scratch one, and every registered solver over N
// on the paper's set-up. Solvers are found through the registry, as the tests find them.
#include <benchmark/benchmark.h>
#include <sys/resource.h>

#include <chrono>
#include <map>
#include <memory>

#include "model/generator.hpp"
#include "solvers/registry.hpp"

namespace {

using namespace platoon;

/// A figure of a solver's own report, read through the CSV cells it declares (0 when it
/// has no such column): the benchmark knows no solver's result type.
double report_figure(const SolverEntry& solver, const Game& game, const Result& result, const std::string& column) {
  if (!result.report) return 0;
  const std::vector<std::string> cells = result.report->csv_cells(game);
  for (std::size_t k = 0; k < solver.csv_columns.size() && k < cells.size(); ++k) {
    if (solver.csv_columns[k] == column && !cells[k].empty()) return std::stod(cells[k]);
  }
  return 0;
}

/// Peak resident memory of this process so far, in MiB.
double peak_rss_mib() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_maxrss) / 1024.0;
}

/// The large set-up: a random tree of 10,000 nodes, edges 5-50 km, preferred
/// times U(0, 86400), windows +-500 s, the paper's kp and kt.
const Game& large_game(int vehicles) {
  static std::map<int, std::unique_ptr<Game>> cache;
  auto& slot = cache[vehicles];
  if (!slot) {
    GeneratorOptions o;
    o.network = "random";
    o.nodes = 10000;
    o.vehicles = vehicles;
    o.alpha = 86400;
    o.window = 500;
    o.seed = 1;
    slot = std::make_unique<Game>(generate_instance(o));
  }
  return *slot;
}

void run_solver(benchmark::State& state, const Game& game, const std::string& name, const Options& options) {
  const SolverEntry* solver = find_solver(name);
  Result result;
  for (auto _ : state) {
    result = solver->solve(game, options, Hooks{});
    benchmark::DoNotOptimize(result.profile.data());
  }
  state.counters["rounds"] = static_cast<double>(result.stats.rounds);
  state.counters["moves"] = static_cast<double>(result.stats.moves);
  state.counters["peak_rss_MiB"] = peak_rss_mib();
}

void BM_BestResponseLarge(benchmark::State& state) {
  run_solver(state, large_game(static_cast<int>(state.range(0))), "best-response", Options{});
}
BENCHMARK(BM_BestResponseLarge)
    ->Arg(100000)
    ->Unit(benchmark::kSecond)
    ->Iterations(1)
    ->Repetitions(3)
    ->ReportAggregatesOnly(true);

/// Both best responses on the same game in one run: counters give each one's seconds and
/// the ratio.
void BM_IncrementalSpeedup(benchmark::State& state) {
  const Game& game = large_game(static_cast<int>(state.range(0)));
  const SolverEntry* solver = find_solver("best-response");
  Options plain;
  plain.values.set("incremental", false);
  double plain_seconds = 0;
  double fast_seconds = 0;
  for (auto _ : state) {
    auto start = std::chrono::steady_clock::now();
    const Result a = solver->solve(game, plain, Hooks{});
    auto middle = std::chrono::steady_clock::now();
    const Result b = solver->solve(game, Options{}, Hooks{});
    auto end = std::chrono::steady_clock::now();
    if (a.profile != b.profile) state.SkipWithError("the two best responses disagree");
    plain_seconds += std::chrono::duration<double>(middle - start).count();
    fast_seconds += std::chrono::duration<double>(end - middle).count();
  }
  state.counters["plain_s"] = plain_seconds / static_cast<double>(state.iterations());
  state.counters["incremental_s"] = fast_seconds / static_cast<double>(state.iterations());
  state.counters["speedup"] = plain_seconds / fast_seconds;
}
BENCHMARK(BM_IncrementalSpeedup)
    ->Arg(2000)
    ->Unit(benchmark::kSecond)
    ->Iterations(1)
    ->Repetitions(3)
    ->ReportAggregatesOnly(true);

/// The paper's 1,600 draws at N = 10 (alpha 0..1500 step 100, seeds 1..100).
std::vector<Game> paper_study_games() {
  std::vector<Game> games;
  for (int alpha = 0; alpha <= 1500; alpha += 100) {
    for (int seed = 1; seed <= 100; ++seed) {
      GeneratorOptions o;
      o.vehicles = 10;
      o.alpha = alpha;
      o.seed = static_cast<std::uint64_t>(seed);
      games.emplace_back(generate_instance(o));
    }
  }
  return games;
}

/// `enumerate` alone on the paper's 1,600 draws: the same solves bench/python_bench.py makes
/// from Python, so that the module's overhead is the difference.
void BM_EnumeratePaperStudy(benchmark::State& state) {
  const std::vector<Game> games = paper_study_games();
  const SolverEntry* enumerate = find_solver("enumerate");
  for (auto _ : state) {
    for (const Game& game : games) {
      const Result result = enumerate->solve(game, Options{}, Hooks{});
      if (result.status != Status::optimal) state.SkipWithError("not solved");
      benchmark::DoNotOptimize(result.profile.data());
    }
  }
  state.counters["instances"] = static_cast<double>(games.size());
}
BENCHMARK(BM_EnumeratePaperStudy)->Unit(benchmark::kSecond)->Iterations(1)->Repetitions(5)->ReportAggregatesOnly(true);

/// The exact work of the paper's study: all pure NE (with W*) and max Phi for N = 10,
/// alpha 0..1500 step 100, 100 seeds each: 1,600 instances per iteration.
void BM_PaperStudyExact(benchmark::State& state) {
  const std::vector<Game> games = paper_study_games();
  const SolverEntry* enumerate = find_solver("enumerate");
  const SolverEntry* potential = find_solver("potential-max");
  double equilibria = 0;
  for (auto _ : state) {
    equilibria = 0;
    for (const Game& game : games) {
      const Result a = enumerate->solve(game, Options{}, Hooks{});
      const Result b = potential->solve(game, Options{}, Hooks{});
      if (a.status != Status::optimal || b.status != Status::optimal) state.SkipWithError("not solved");
      equilibria += report_figure(*enumerate, game, a, "equilibrium_count");
    }
  }
  state.counters["instances"] = static_cast<double>(games.size());
  state.counters["mean_NE"] = equilibria / static_cast<double>(games.size());
}
BENCHMARK(BM_PaperStudyExact)->Unit(benchmark::kSecond)->Iterations(1)->Repetitions(3)->ReportAggregatesOnly(true);

/// W* and max Phi proven at N = 50 (alpha 1500) for seeds 1 to 10, each solve with a 60 s
/// limit: the total time, the slowest solve and how many were proven (`optimal`).
/// The paper's set-up with N vehicles in alpha, seeds 1 to `seeds`.
std::vector<Game> paper_seeds(int vehicles, double alpha, int seeds) {
  std::vector<Game> games;
  for (int seed = 1; seed <= seeds; ++seed) {
    GeneratorOptions o;
    o.vehicles = vehicles;
    o.alpha = alpha;
    o.seed = static_cast<std::uint64_t>(seed);
    games.emplace_back(generate_instance(o));
  }
  return games;
}

/// Each game solved by each of `solvers` with a 60 s limit, every iteration: counters
/// `optimal` (solves that ended optimal), `solves` and `slowest_s`.
void solve_each(benchmark::State& state, const std::vector<Game>& games, const std::vector<std::string>& solvers) {
  Options options;
  options.limits.time_seconds = 60;
  double optimal = 0, slowest = 0;
  for (auto _ : state) {
    optimal = slowest = 0;
    for (const Game& game : games) {
      for (const std::string& name : solvers) {
        const Result r = find_solver(name)->solve(game, options, Hooks{});
        optimal += r.status == Status::optimal ? 1 : 0;
        slowest = std::max(slowest, r.stats.seconds);
      }
    }
  }
  state.counters["optimal"] = optimal;
  state.counters["solves"] = static_cast<double>(solvers.size() * games.size());
  state.counters["slowest_s"] = slowest;
}

void BM_ExactAtFifty(benchmark::State& state) {
  solve_each(state, paper_seeds(50, 1500, 10), {"optimum", "potential-max"});
}
BENCHMARK(BM_ExactAtFifty)->Unit(benchmark::kSecond)->Iterations(1)->Repetitions(3)->ReportAggregatesOnly(true);

/// `enumerate` on the 400-truck hub day (t ~ U(0, 86400), +-500 s, seeds 1-5): the exact
/// NE count, best and worst NE, PoA and PoS of each (10^64 NE on seed 1), where listing
/// the sub-games' NE one by one took 64 s on seed 1 before they were handed over to the
/// frontier count.
void BM_EnumerateHubDay400(benchmark::State& state) { solve_each(state, paper_seeds(400, 86400, 5), {"enumerate"}); }
BENCHMARK(BM_EnumerateHubDay400)->Unit(benchmark::kSecond)->Iterations(1)->Repetitions(3)->ReportAggregatesOnly(true);

/// Every registered solver on the paper's set-up (alpha 1500, seed 1), over N, with a
/// 10 s limit per solve (a stopped solve is counted in `limit_reached`); solvers with an
/// `engine` option once per engine (and the MILP once per formulation).
void register_solver_families() {
  struct Variant {
    std::string label;
    const SolverEntry* solver;
    OptionValues values;
  };
  std::vector<Variant> variants;
  for (const SolverEntry& entry : registered_solvers()) {
    const OptionSpec* engine = entry.option("engine");
    if (engine == nullptr) {
      variants.push_back({entry.name, &entry, {}});
      continue;
    }
    for (const std::string& choice : engine->choices) {
      OptionValues values;
      values.set("engine", choice);
      variants.push_back(
          {entry.name + (choice == to_string(engine->default_value) ? "" : "[" + choice + "]"), &entry, values});
    }
    // The MILP's first formulation too, for the root-gap comparison in docs/benchmarks.md.
    if (const OptionSpec* formulation = entry.option("formulation")) {
      for (const std::string& choice : formulation->choices) {
        if (choice == to_string(formulation->default_value)) continue;
        OptionValues values;
        values.set("engine", std::string("milp"));
        values.set("formulation", choice);
        variants.push_back({entry.name + "[milp-" + choice + "]", &entry, values});
      }
    }
  }
  for (const Variant& v : variants) {
    auto* bench = benchmark::RegisterBenchmark(("BM_Solver/" + v.label).c_str(), [v](benchmark::State& state) {
      GeneratorOptions o;
      o.vehicles = static_cast<int>(state.range(0));
      o.alpha = 1500;
      o.seed = 1;
      const Game game(generate_instance(o));
      Options options;
      options.limits.time_seconds = 10;
      options.values = v.values;
      Result result;
      for (auto _ : state) {
        result = v.solver->solve(game, options, Hooks{});
        benchmark::DoNotOptimize(result.profile.data());
      }
      state.counters["limit_reached"] = result.status == Status::limit_reached ? 1 : 0;
      state.counters["nodes"] = static_cast<double>(result.stats.nodes);
      if (result.report) state.counters["NE"] = report_figure(*v.solver, game, result, "equilibrium_count");
    });
    bench->Unit(benchmark::kMillisecond);
    for (int n : {5, 10, 15, 20, 30, 50}) bench->Arg(n);
  }
}

}  // namespace

int main(int argc, char** argv) {
  register_solver_families();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
