#pragma once
/// The study library: many instances x many solvers, tidy CSV out, resumable, parallel.
/// Experiments that run solvers over many instances live here, not in the command.

#include <atomic>
#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <ostream>
#include <string>
#include <vector>

#include "model/deviation_cost.hpp"
#include "model/saving_model.hpp"
#include "solvers/registry.hpp"

namespace platoon {

/// One solver as a study runs it: the label of its rows, the plug-in and its options
/// (by the names of the plug-in's option table, checked when the config is read).
struct StudySolver {
  std::string label;
  const SolverEntry* solver = nullptr;
  OptionValues values;
};

/// A study as its config file describes it (`platoon-study/1`). Defaults: the paper's study.
struct StudyConfig {
  std::string name = "paper";
  std::string network = "paper";  ///< "paper" or "random"
  int nodes = 13;                 ///< random trees
  std::vector<int> vehicles = {10};
  std::vector<double> alphas;  ///< default 0, 100, ..., 1500
  std::uint64_t first_seed = 1;
  int seeds = 100;
  /// Window half-widths, s: every draw is generated once per width (with several, the
  /// rows of each width pool as group "window-W").
  std::vector<double> windows = {500};
  /// Fleet owners per instance (`fleets.counts`): each generated draw is studied once per
  /// count k, its trucks given to k owners by `fleet_split`; empty: no owners (every
  /// truck its own player, as in the paper).
  std::vector<int> fleets;
  /// How trucks go to owners: "uniform" (each truck to one of k owners at random),
  /// "destination" (each destination node to one of k owners at random, its trucks with
  /// it) or "shares" (each truck to owner j with probability fleet_shares[j]).
  std::string fleet_split = "uniform";
  std::vector<double> fleet_shares;
  std::shared_ptr<const SavingModel> saving;       ///< default follower kp = 5e-5
  std::shared_ptr<const DeviationCost> deviation;  ///< default linear kt = 0.015
  std::vector<StudySolver> solvers;                ///< default the five of the paper's study
  /// The label whose rows give each instance's W* for the comparison columns (a solver
  /// that proves W*, added to `solvers` when the config names one it does not run); empty:
  /// any row that proves it.
  std::string reference;
  /// Pairs of labels whose paired comparison summary.md shows; empty: every solver against
  /// the first that proves W* and against best-response (default_comparisons).
  std::vector<std::pair<std::string, std::string>> compare;
  Limits limits;                     ///< per solve; default 60 s
  bool force = false;                ///< accept an estimated workload above the cap
  std::string instances_dir;         ///< non-empty: solve these files instead of generating
  bool skip_bad_files = false;       ///< leave out files that are not valid instances
  std::ostream* warnings = nullptr;  ///< where to say what was left out (not part of the study)
  /// The paper's convergence example for the evolution figure (0 vehicles: none).
  int example_vehicles = 5;
  double example_alpha = 15000;
  std::uint64_t example_seed = 1854;

  StudyConfig();
};

/// Parses a config; unknown or invalid keys (solver options included) are rejected by name
/// (InvalidInput).
StudyConfig parse_study_config(const std::string& text);
/// The config as `platoon-study/1` JSON: parse_study_config reads it back to the same
/// study. Saved as the output directory's config.json.
nlohmann::ordered_json study_config_to_json(const StudyConfig& config);

/// Which part of a study one process runs (`--shard I/K`, 1 <= I <= K): a deterministic
/// share of the instances, balanced by an estimate of their cost, not by their count. The
/// K shard directories are joined by merge_shards. count 0: the whole study.
struct StudyShard {
  int index = 0;
  int count = 0;
  bool active() const { return count > 0; }
};
/// "I/K" as a shard; InvalidInput naming `where` otherwise.
StudyShard parse_shard(const std::string& text, const std::string& where = "--shard");

class Ranks;

struct StudyRun {
  std::string output_dir = "study-out";
  int threads = 0;                            ///< 0: every core this process may run on
  const std::atomic<bool>* cancel = nullptr;  ///< Ctrl-C
  std::ostream* progress = nullptr;           ///< a terminal to draw a progress bar on, or null
  StudyShard shard;                           ///< the whole study unless active
  /// The ranks of an MPI launch, which share the items (rank 0 writes every file), or null
  /// for this process alone. Every rank calls run_study with the same config and run.
  Ranks* ranks = nullptr;
};

/// What one rank solved in a distributed study (rank 0 counts its own threads' rows too).
struct RankLoad {
  std::size_t rows = 0;
  double seconds = 0;  ///< the solves' own times
};

struct StudyOutcome {
  std::size_t rows = 0;          ///< rows in runs.csv now (in item order)
  std::size_t kept = 0;          ///< rows done and on disk now, in runs.csv or landed.csv
  std::size_t resumed = 0;       ///< rows of an earlier run kept (their fingerprints match)
  std::size_t changed = 0;       ///< earlier rows recomputed: their instance or solver options changed
  std::size_t reprogrammed = 0;  ///< earlier rows recomputed: another build of the program wrote them
  std::size_t limit_rows = 0;    ///< rows of this run whose solver hit a limit
  std::size_t planned = 0;       ///< rows this run is to hold (a shard's share, or the whole study)
  bool interrupted = false;
  double seconds = 0;
  std::vector<RankLoad> loads;  ///< per rank, on rank 0 of a distributed run; empty otherwise
};

/// Runs the study into run.output_dir: runs.csv (one row per instance x solver, written in
/// a fixed order whatever the thread or rank count), then summary.csv, summary.md and
/// evolution.csv. Each row is also appended to landed.csv the moment it is solved, so a
/// crash loses only the solves in flight; a rerun into the same directory resumes from
/// both files. A shard writes config.json, shard.json and its rows only (merge_shards
/// writes the summaries). A bad instance file is InvalidInput; a worker's bug or bad_alloc
/// reaches the caller as it was thrown. With run.ranks, every rank calls this; ranks
/// other than 0 return an empty outcome, and an error on any rank stops every rank
/// (rank 0 throws it, the others RankStopped).
StudyOutcome run_study(const StudyConfig& config, const StudyRun& run);

struct MergeOutcome {
  std::size_t rows = 0;
  int shards = 0;
  bool generated = false;  ///< a generated study (evolution.csv written), not instance files
};

/// Joins the directories of shards 1/K..K/K of one study into `output`: config.json,
/// runs.csv in the single run's order (so it equals a single run's, timing aside),
/// summaries and evolution.csv. Refuses (InvalidInput, naming the directory or shard) a
/// directory that is not a finished shard, shards of different studies or of different
/// K, a shard given twice and a missing one, before writing anything.
MergeOutcome merge_shards(const std::vector<std::string>& shard_dirs, const std::string& output);

/// evolution.csv in `dir`: the profile after each move of Algorithm 1 on the config's
/// convergence example (nothing when it has none).
void write_evolution(const StudyConfig& config, const std::string& dir);

/// The header of runs.csv: the shared columns, with the columns of the study's solvers'
/// reports (each once, in the order of the solvers) before the timing columns.
std::vector<std::string> runs_columns(const StudyConfig& config);

/// summary.csv, summary.md and comparisons.csv from `dir`/runs.csv alone (and the pairs to
/// compare, from `dir`/config.json): per N x alpha x solver, the rows, those stopped by a
/// limit, each figure's mean with its 95% interval, W against W*, which NE each solver
/// ends at, and the paired comparisons.
void write_summaries(const std::string& dir);

/// Draws the plots of `dir` with a plot script (study/plot_study.py unless named), found
/// beside the program (<bin>/../share/platoon or <bin>/share/platoon). False, with the
/// reason on `err` under `command_name`, when they could not be drawn.
bool draw_plots(const std::string& dir, std::ostream& err, const std::string& script_name = "plot_study.py",
                const std::string& command_name = "platoon study");

/// Runs a plot script found as draw_plots finds it (plot_study.py, plot_dynamics.py,
/// plot_search.py, plot_hub.py, plot_logit.py) with `args`, under the one interpreter
/// every plot uses (PLATOON_PYTHON: Debian's /usr/bin/python3, which has matplotlib).
/// Returns the script's exit status; InvalidInput when the script is not installed.
int run_plot_script(const std::string& script_name, const std::vector<std::string>& args, std::ostream& err);

/// The cores this process may run on (an MPI launcher or a batch system may bind it to
/// fewer than the machine has).
int usable_cores();

/// The file that is the running program, whose directory holds the plot scripts and whose
/// bytes are its version: /proc/self/exe for the command. A library loaded into another
/// program (the Python module) names its own file before any study runs.
void set_program_file(const std::string& path);
std::string program_file();

/// What identifies the running program's build in runs.csv (`program`): a hash of its
/// executable, so that any change of code gives rows a new provenance.
const std::string& program_version();

/// The cells of a runs.csv line (no field holds a comma; an empty last cell is kept).
std::vector<std::string> csv_cells(const std::string& line);

/// The bytes of a file of a study's directory, or "" when it is missing or unreadable.
std::string file_bytes(const std::string& path);

/// Writes `text` to `path` through a temporary file, so a reader never sees half of it.
void write_atomically(const std::string& path, const std::string& text);

/// True when `dir` holds rows of an earlier run (runs.csv or landed.csv), which a run
/// into it resumes from.
bool holds_study_rows(const std::string& dir);
/// Removes the files a study writes into `dir` (its CSVs, summaries, markers, config and the
/// plots its plots.json names), nothing else, so that the next run starts afresh; returns
/// how many were removed.
std::size_t clear_study_directory(const std::string& dir);

/// Creates `dir` and its parents; InvalidInput at `dir` (with the system's reason) when it
/// cannot be made or a file is in the way.
void make_output_directory(const std::string& dir);

}  // namespace platoon
