#pragma once
/// The subcommands of `platoon`. Each returns the exit status (0 done, 2 bad input,
/// 3 limit reached) and writes its output only once it is complete.

#include <atomic>
#include <nlohmann/json.hpp>
#include <ostream>
#include <string>
#include <vector>

#include "cli/solver_flags.hpp"
#include "model/generator.hpp"
#include "model/network_generator.hpp"
#include "solvers/solver.hpp"

namespace platoon::cli {

struct GenerateArgs {
  GeneratorOptions options;
  bool nodes_given = false;  ///< --nodes was on the command line
  bool split_given = false;  ///< --fleet-split was on the command line
};
int run_generate(const GenerateArgs& args, std::ostream& out);

struct SolveArgs {
  std::string file;
  std::string solver = "best-response";
  Options options;    ///< the shared limits and --trace
  SolverFlags flags;  ///< the solver's own options
  std::string format = "json";
  double memory_mib = 4096;
};
int run_solve(const SolveArgs& args, std::ostream& out, const std::atomic<bool>* cancel);

struct EvaluateArgs {
  std::string instance;
  std::string solution;
  std::string format = "json";
};
int run_evaluate(const EvaluateArgs& args, std::ostream& out);

/// `platoon network`: the network game of one `platoon-network/1` file, by Algorithm 1
/// (`best-response`) or every pure NE by brute force (`enumerate`, up to max_profiles).
struct NetworkArgs {
  std::string file;
  std::string solver = "best-response";
  std::string format = "json";
  double max_profiles = 1e6;
};
int run_network(const NetworkArgs& args, std::ostream& out);
/// What `platoon network solve` prints as JSON (`platoon-network-solution/1`), and its text
/// report into `text` when given; `where` names the input in the refusal of a game too
/// large for the brute force. The command and the Python module both call it.
nlohmann::ordered_json network_solution(const NetworkGame& game, const std::string& solver, double max_profiles,
                                        const std::string& where, std::string* text = nullptr);
/// `platoon network generate`: a corridor day as platoon-network/1 JSON.
int run_network_generate(const CorridorOptions& options, std::ostream& out);

/// Every registered solver with its description and option table: "text" or "markdown".
int run_list_solvers(std::ostream& out, const std::string& format = "text");
/// One solver's options, for `platoon solve --solver NAME --help`.
void print_solver_options(const std::string& name, std::ostream& out);

struct StudyArgs {
  std::string config;     ///< empty: the paper's study
  std::string instances;  ///< solve these files instead
  std::string output = "study-out";
  int threads = 0;
  bool plots = true;
  bool skip_bad_files = false;
  bool fresh = false;  ///< remove an earlier run's files from the output first
  std::string shard;   ///< "I/K", or empty for the whole study
};
/// Exit 0 when finished, 130 when interrupted (the rows so far are kept).
int run_study_command(const StudyArgs& args, std::ostream& err, const std::atomic<bool>* cancel);

struct MergeArgs {
  std::vector<std::string> shards;
  std::string output;
  bool plots = true;
};
/// Joins shard directories into one study directory; exit 2, writing nothing, when they
/// are not the complete shards of one study.
int run_merge(const MergeArgs& args, std::ostream& err);

struct SearchArgs {
  std::string config;  ///< empty: the default search (the paper's box)
  std::string output = "search-out";
  int threads = 0;
  bool plots = true;
};
/// `platoon search-worst`: exit 0 when finished, 130 when interrupted (nothing written).
int run_search_command(const SearchArgs& args, std::ostream& err, const std::atomic<bool>* cancel);

/// Refuses (exit 2, nothing written) when the strategic form exceeds kMaxNfgPayoffs.
/// With `output`, writes that file (whole or not at all) instead of `out`.
int run_export_nfg(const std::string& file, const std::string& output, bool rational, std::ostream& out);

}  // namespace platoon::cli

namespace platoon::cli {

struct AnalyzeArgs {
  std::string file;
  std::string rule = "best";  ///< best, better or logit
  std::string start;          ///< a solution file to start from; empty: s = t
  std::vector<double> betas{0.5, 1, 2, 4, 8};
  std::int64_t max_states = 10'000'000;
  std::int64_t max_profiles = 10'000'000;
  std::string method = "auto";  ///< logit: auto, lu or reversible
  double time_seconds = 0;
  double memory_mib = 4096;
  std::string output;  ///< directory for the CSVs and plots; empty: none
  bool plots = true;
  std::string format = "json";
};
/// What an analysis of the dynamics found: the `platoon-dynamics/1` report, its text, its
/// CSV (end_points.csv or logit.csv) and whether a limit stopped it.
// Its implicit members only move a json and strings, which do not throw; clang-tidy 14
// follows json's constructor into a throw for value types it is never given.
struct DynamicsAnalysis {  // NOLINT(bugprone-exception-escape)
  nlohmann::ordered_json report;
  std::string text;
  std::string csv_name;
  std::string csv;
  bool stopped = false;
};
/// The analysis itself (args.file, start, output and format are not read): the command's
/// and the Python module's. InvalidInput at `rule`, `method`, `beta`, `max-states`,
/// `max-profiles`, `time-limit` or `memory-limit` for a bad setting.
DynamicsAnalysis analyze_dynamics(const Game& game, const Profile& start, const AnalyzeArgs& args,
                                  const std::atomic<bool>* cancel);
/// dynamics.json, the CSV and (with `plots`) its plot, into `dir`.
void write_dynamics_files(const DynamicsAnalysis& analysis, const std::string& dir, bool plots, std::ostream& err);

/// `platoon analyze dynamics`: the dynamics as an exact Markov chain. Exit 3 when a limit
/// (state count, memory, time) stopped it, with what was solved so far.
int run_analyze_dynamics(const AnalyzeArgs& args, std::ostream& out, std::ostream& err,
                         const std::atomic<bool>* cancel);

}  // namespace platoon::cli
