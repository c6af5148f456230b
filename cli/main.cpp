// The `platoon` command: parses arguments, calls the library, maps errors to exit codes.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <optional>

#include "cli/commands.hpp"
#include "model/errors.hpp"
#include "model/json_reader.hpp"
#include "study/ranks.hpp"
#include "study/study.hpp"

namespace {

using namespace platoon::cli;

std::atomic<bool> g_interrupted{false};
extern "C" void on_interrupt(int) { g_interrupted.store(true); }

CLI::Validator limit(const std::string& name);

/// Every subcommand's arguments, filled by parsing.
struct Arguments {
  GenerateArgs generate;
  SolveArgs solve;
  EvaluateArgs evaluate;
  NetworkArgs network;
  platoon::CorridorOptions corridor;
  StudyArgs study;
  MergeArgs merge;
  AnalyzeArgs analyze;
  SearchArgs search;
  std::string nfg_file;
  std::string nfg_output;
  bool nfg_rational = false;
  std::string solvers_format = "text";
  std::string plot_kind;
};

CLI::App* add_generate(CLI::App& app, GenerateArgs& gen) {
  auto* generate = app.add_subcommand("generate", "print a random instance (the paper's set-up or a random tree)");
  generate->add_option("--network", gen.options.network, "paper or random")
      ->check(CLI::IsMember({"paper", "random"}))
      ->capture_default_str();
  generate->add_option("--nodes", gen.options.nodes, "random tree: number of nodes, origin included")
      ->check(CLI::Range(2, 10'000'000))
      ->capture_default_str();
  generate->add_option("--vehicles", gen.options.vehicles, "number of vehicles")
      ->required()
      ->check(CLI::Range(1, 5'000'000));
  generate->add_option("--alpha", gen.options.alpha, "preferred times are U(0, alpha) seconds")
      ->required()
      ->check(CLI::Range(0.0, 1e9));
  generate->add_option("--window", gen.options.window, "window half-width, seconds")
      ->check(CLI::Range(0.0, 1e9))
      ->capture_default_str();
  generate->add_option("--seed", gen.options.seed, "random seed")->capture_default_str();
  generate->add_option("--fleets", gen.options.fleets, "give the trucks to K fleet owners F1..FK (0: none)")
      ->check(CLI::Range(0, 5'000'000))
      ->capture_default_str();
  generate
      ->add_option("--fleet-split", gen.options.fleet_split,
                   "with --fleets: uniform (each truck to an owner at random) or destination (each destination "
                   "to an owner, its trucks with it), as a study's fleets.split")
      ->check(CLI::IsMember({"uniform", "destination"}))
      ->capture_default_str();
  generate->callback([generate, &gen] {
    gen.nodes_given = generate->count("--nodes") > 0;
    gen.split_given = generate->count("--fleet-split") > 0;
  });
  return generate;
}

CLI::App* add_solve(CLI::App& app, SolveArgs& sol) {
  auto* solve = app.add_subcommand("solve", "solve an instance and print the solution (JSON)");
  solve->add_option("file", sol.file, "instance file")->required();
  solve->add_option("--solver", sol.solver, "solver name (see `platoon solvers`)")->capture_default_str();
  solve->add_option("--time-limit", sol.options.limits.time_seconds, "wall-clock seconds; 0 for none")
      ->check(limit("time-limit"));
  solve->add_option("--node-limit", sol.options.limits.nodes, "search nodes (sweeps for the dynamics); 0 for none")
      ->check(limit("node-limit"));
  solve->add_option("--memory-limit", sol.memory_mib, "MiB of resident memory before a solver stops")
      ->check(limit("memory-limit"))
      ->capture_default_str();
  solve->add_flag("--trace", sol.options.trace, "record every move of the dynamics");
  solve->add_option("--format", sol.format, "json or text")
      ->check(CLI::IsMember({"json", "text"}))
      ->capture_default_str();
  sol.flags.add_to(*solve);
  return solve;
}

CLI::App* add_evaluate(CLI::App& app, EvaluateArgs& ev) {
  auto* evaluate = app.add_subcommand("evaluate", "recompute every figure of a solution and list improvements");
  evaluate->add_option("file", ev.instance, "instance file")->required();
  evaluate->add_option("solution", ev.solution, "solution file (platoon-solution/1); - for standard input")->required();
  evaluate->add_option("--format", ev.format, "json or text")
      ->check(CLI::IsMember({"json", "text"}))
      ->capture_default_str();
  return evaluate;
}

CLI::App* add_study(CLI::App& app, StudyArgs& st) {
  auto* study = app.add_subcommand("study", "run a study (default: the paper's) and write CSV, tables and plots");
  study->add_option("config", st.config, "study config (platoon-study/1); default: the paper's study");
  study->add_option("--instances", st.instances, "solve every .json instance file in this directory instead");
  study->add_option("--output", st.output, "output directory")->capture_default_str();
  study
      ->add_option("--threads", st.threads,
                   "worker threads; 0 for every core this process may use (under mpirun: the rank's cores)")
      ->check(CLI::Range(0, 256))
      ->capture_default_str();
  study->add_flag("!--no-plots", st.plots, "skip the matplotlib plots");
  study->add_flag("--fresh", st.fresh,
                  "remove an earlier run's files from the output directory first (default: resume from them)");
  study->add_flag("--skip-bad-files", st.skip_bad_files,
                  "with --instances: leave out files that are not valid instances (default: refuse them all, named)");
  study->add_option("--shard", st.shard,
                    "I/K: run shard I of K (a share of the instances balanced by estimated cost); join the K "
                    "directories with `platoon merge`");
  return study;
}

CLI::App* add_search(CLI::App& app, SearchArgs& se) {
  auto* search = app.add_subcommand(
      "search-worst", "search for the instances on which selfishness loses most (NLopt and random sampling)");
  search->add_option("config", se.config, "search config (platoon-search/1); default: the paper's box, N = 2..8");
  search->add_option("--output", se.output, "output directory")->capture_default_str();
  search->add_option("--threads", se.threads, "worker threads; 0 for every core this process may use")
      ->check(CLI::Range(0, 256))
      ->capture_default_str();
  search->add_flag("!--no-plots", se.plots, "skip the matplotlib plot");
  return search;
}

CLI::App* add_merge(CLI::App& app, MergeArgs& mg) {
  auto* merge = app.add_subcommand("merge", "join the directories of a study's shards (study --shard I/K) into one");
  merge->add_option("shards", mg.shards, "the K shard directories, in any order")->required();
  merge->add_option("--output", mg.output, "the merged study's directory")->required();
  merge->add_flag("!--no-plots", mg.plots, "skip the matplotlib plots");
  return merge;
}

CLI::App* add_analyze(CLI::App& app, AnalyzeArgs& an) {
  auto* analyze = app.add_subcommand("analyze", "analyses of one game beyond a solver's answer");
  analyze->require_subcommand(1);
  auto* dynamics = analyze->add_subcommand(
      "dynamics", "the dynamics as an exact Markov chain: where random-order play ends, or logit-response dynamics");
  dynamics->add_option("file", an.file, "instance file")->required();
  dynamics
      ->add_option("--rule", an.rule,
                   "best: a random vehicle takes its best response; better: a random improving (vehicle, slot); "
                   "logit: a random vehicle picks slot a with probability ~ exp(beta u)")
      ->check(CLI::IsMember({"best", "better", "logit"}))
      ->capture_default_str();
  dynamics->add_option("--start", an.start, "start from this solution file's departures (default: s = t)");
  dynamics->add_option("--beta", an.betas, "logit: the noise levels beta, 1/$ (comma-separated)")
      ->delimiter(',')
      ->check(CLI::Range(0.0, 1e6))
      ->capture_default_str();
  dynamics->add_option("--max-states", an.max_states, "best/better: most reachable profiles explored")
      ->check(CLI::Range(std::int64_t{1}, std::int64_t{1'000'000'000}))
      ->capture_default_str();
  dynamics->add_option("--max-profiles", an.max_profiles, "logit: most profiles (the chain's states)")
      ->check(CLI::Range(std::int64_t{1}, std::int64_t{1'000'000'000}))
      ->capture_default_str();
  dynamics
      ->add_option("--method", an.method,
                   "logit: lu (UMFPACK, any chain), reversible (detailed balance and conjugate gradients, "
                   "large chains), auto (reversible, lu where detailed balance fails)")
      ->check(CLI::IsMember({"auto", "lu", "reversible"}))
      ->capture_default_str();
  dynamics->add_option("--time-limit", an.time_seconds, "wall-clock seconds; 0 for none")->check(limit("time-limit"));
  dynamics->add_option("--memory-limit", an.memory_mib, "MiB of resident memory, factorisations included")
      ->check(limit("memory-limit"))
      ->capture_default_str();
  dynamics->add_option("--output", an.output, "also write dynamics.json, the CSV and its plot into this directory");
  dynamics->add_flag("!--no-plots", an.plots, "with --output: skip the matplotlib plot");
  dynamics->add_option("--format", an.format, "json or text")
      ->check(CLI::IsMember({"json", "text"}))
      ->capture_default_str();
  return dynamics;
}

/// An unknown first word is a mistyped command far more often than anything else: name
/// it and the nearest command, rather than CLI11's "A subcommand is required".
std::optional<int> unknown_command(const CLI::App& app, int argc, char** argv) {
  if (argc < 2 || argv[1][0] == '-') return std::nullopt;
  const std::string word = argv[1];
  std::string nearest;
  std::size_t best = 1000;
  for (const CLI::App* sub : app.get_subcommands([](const CLI::App*) { return true; })) {
    if (sub->get_name() == word) return std::nullopt;
    const std::size_t d = platoon::edit_distance(sub->get_name(), word);
    if (d < best) {
      best = d;
      nearest = sub->get_name();
    }
  }
  std::cerr << "platoon: unknown command \"" << word << "\"";
  if (best <= 3) std::cerr << " (did you mean \"" << nearest << "\"?)";
  std::cerr << "\n(run `platoon --help` for the commands)\n";
  return 2;
}

/// A shared limit (platoon::limit_problem), refused with the words the Python module uses.
CLI::Validator limit(const std::string& name) {
  return CLI::Validator([name](std::string& text) { return platoon::limit_problem(name, text); },
                        name == "time-limit"   ? "SECONDS"
                        : name == "node-limit" ? "NODES"
                                               : "MiB");
}

/// Help, version and parse errors; nullopt when parsing succeeded and a command should run.
std::optional<int> parse(CLI::App& app, const CLI::App& solve, const Arguments& args, int argc, char** argv) {
  try {
    app.parse(argc, argv);
    return std::nullopt;
  } catch (const CLI::CallForHelp& e) {
    const int status = app.exit(e);
    // `solve --solver NAME --help` also lists that solver's own options.
    if (solve.parsed() && solve.count("--solver") > 0) {
      try {
        print_solver_options(args.solve.solver, std::cout);
      } catch (const platoon::InvalidInput& bad) {
        std::cerr << "platoon: " << bad.what() << "\n";
        return 2;
      }
    }
    return status;
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "platoon: " << e.what() << "\n(run `platoon --help` for usage)\n";
    return 2;
  }
}

int run_command(int argc, char** argv) {
  CLI::App app{"platoon: exact optimisation and benchmarking of the multi-fleet platoon matching game"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("platoon 0.1"));
  Arguments args;
  const CLI::App* generate = add_generate(app, args.generate);
  const CLI::App* solve = add_solve(app, args.solve);
  const CLI::App* evaluate = add_evaluate(app, args.evaluate);
  const CLI::App* study = add_study(app, args.study);
  const CLI::App* merge = add_merge(app, args.merge);
  const CLI::App* search = add_search(app, args.search);
  const CLI::App* dynamics = add_analyze(app, args.analyze);
  auto* export_nfg = app.add_subcommand("export-nfg", "write the game in Gambit's strategic-form .nfg format");
  export_nfg->add_option("file", args.nfg_file, "instance file")->required();
  export_nfg->add_option("--output", args.nfg_output, "write this file (whole, or not at all) instead of stdout");
  export_nfg->add_flag(
      "--rational", args.nfg_rational,
      "payoffs as exact rationals a/b of the file's decimals (default: shortest decimals of the doubles)");
  auto* plot = app.add_subcommand(
      "plot", "draw a plot with the plot scripts installed beside the program, under Debian's python3 (matplotlib)");
  plot->add_option("kind", args.plot_kind,
                   "study, dynamics or search (a directory), hub (a study directory), logit (a solution)")
      ->required()
      ->check(CLI::IsMember({"study", "dynamics", "search", "hub", "logit"}));
  // The script's own arguments pass through untouched (its --help lists them).
  plot->allow_extras();
  auto* network = app.add_subcommand("network", "the network game: trucks meeting at hubs of a road network");
  network->require_subcommand(1);
  auto* network_solve =
      network->add_subcommand("solve", "a platoon-network/1 file by Algorithm 1, or every pure NE by brute force");
  network_solve->add_option("file", args.network.file, "network game file (platoon-network/1)")->required();
  network_solve->add_option("--solver", args.network.solver, "best-response (Algorithm 1) or enumerate (brute force)")
      ->check(CLI::IsMember({"best-response", "enumerate"}))
      ->capture_default_str();
  network_solve->add_option("--max-profiles", args.network.max_profiles, "enumerate: most plan profiles it tries")
      ->check(CLI::Range(1.0, 1e9))
      ->capture_default_str();
  network_solve->add_option("--format", args.network.format, "json or text")
      ->check(CLI::IsMember({"json", "text"}))
      ->capture_default_str();
  auto* network_generate =
      network->add_subcommand("generate", "print a random day of trucks on a corridor of hubs (platoon-network/1)");
  platoon::CorridorOptions& corridor = args.corridor;
  network_generate->add_option("--hubs", corridor.hubs, "hubs on the corridor")
      ->check(CLI::Range(2, 10000))
      ->capture_default_str();
  network_generate->add_option("--trucks", corridor.trucks, "trucks in the day")
      ->check(CLI::Range(1, 5000000))
      ->capture_default_str();
  network_generate->add_option("--window", corridor.window, "seconds either side of the preferred time at the origin")
      ->check(CLI::Range(0.0, 1e7))
      ->capture_default_str();
  network_generate->add_option("--max-wait", corridor.max_wait, "seconds each truck may wait in all at later hubs")
      ->check(CLI::Range(0.0, 1e7))
      ->capture_default_str();
  network_generate->add_option("--waiting-cost", corridor.waiting_cost, "$ per second waited at a hub")
      ->check(CLI::Range(0.0, 1e3))
      ->capture_default_str();
  network_generate->add_option("--seed", corridor.seed, "random seed")->capture_default_str();
  auto* solvers = app.add_subcommand("solvers", "list the registered solvers and their options");
  solvers->add_option("--format", args.solvers_format, "text, or markdown (the manual's solver reference)")
      ->check(CLI::IsMember({"text", "markdown"}))
      ->capture_default_str();
  if (const std::optional<int> status = unknown_command(app, argc, argv)) return *status;
  if (const std::optional<int> status = parse(app, *solve, args, argc, argv)) return *status;

  std::signal(SIGINT, on_interrupt);
  // A batch system or mpirun ends a job with SIGTERM: the rows solved so far are kept.
  std::signal(SIGTERM, on_interrupt);
  platoon::Ranks& ranks = platoon::Ranks::world();
  if (ranks.distributed() && !ranks.has_mpi()) {
    std::cerr << "platoon: this build has no MPI (PLATOON_WITH_MPI is OFF), so its " << ranks.size()
              << " processes would each run the whole study: run it without mpirun, or build with MPI\n";
    return 2;
  }
  if (ranks.distributed() && !*study) {
    std::cerr << "platoon: only `platoon study` runs over the ranks of an MPI launch; run this command without "
                 "mpirun\n";
    return 2;
  }
  try {
    if (*generate) return run_generate(args.generate, std::cout);
    if (*solve) return run_solve(args.solve, std::cout, &g_interrupted);
    if (*evaluate) return run_evaluate(args.evaluate, std::cout);
    if (*solvers) return run_list_solvers(std::cout, args.solvers_format);
    if (*network_solve) return run_network(args.network, std::cout);
    if (*network_generate) return run_network_generate(args.corridor, std::cout);
    if (*plot) return platoon::run_plot_script("plot_" + args.plot_kind + ".py", plot->remaining(), std::cerr);
    if (*export_nfg) return run_export_nfg(args.nfg_file, args.nfg_output, args.nfg_rational, std::cout);
    if (*study) return run_study_command(args.study, std::cerr, &g_interrupted);
    if (*merge) return run_merge(args.merge, std::cerr);
    if (*search) return run_search_command(args.search, std::cerr, &g_interrupted);
    if (*dynamics) return run_analyze_dynamics(args.analyze, std::cout, std::cerr, &g_interrupted);
  } catch (const platoon::RankStopped& e) {
    return e.status();  // rank 0 says why
  } catch (const platoon::InvalidInput& e) {
    std::cerr << "platoon: " << e.what() << "\n";
    return 2;
  } catch (const std::bad_alloc&) {
    std::cerr << "platoon: out of memory\n";
    ranks.abort(4);  // the other ranks may be waiting for this one
    return 4;
  } catch (const std::exception& e) {
    // A bug, not bad input: say so rather than let the runtime abort.
    std::cerr << "platoon: internal error: " << e.what() << "\n";
    ranks.abort(70);
    return 70;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  // Rank 0 speaks for an MPI study: the other ranks' errors reach it through the ranks.
  std::ofstream silent;
  std::streambuf* const out = std::cout.rdbuf();
  std::streambuf* const err = std::cerr.rdbuf();
  if (platoon::Ranks::world().rank() != 0) {
    std::cout.rdbuf(silent.rdbuf());
    std::cerr.rdbuf(silent.rdbuf());
  }
  int status = 70;
  try {
    status = run_command(argc, argv);
  } catch (...) {
    std::cerr << "platoon: internal error\n";
  }
  std::cout.rdbuf(out);
  std::cerr.rdbuf(err);
  std::cout.clear();
  std::cerr.clear();
  return status;
}
