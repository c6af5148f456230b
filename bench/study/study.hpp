#pragma once
/// The study harness: many instances x many solvers, tidy CSV out, resumable, parallel.

#include <atomic>
#include <cstdint>
#include <memory>
#include <ostream>
#include <string>
#include <vector>

#include "model/deviation_cost.hpp"
#include "model/saving_model.hpp"
#include "solvers/solver.hpp"

namespace platoon {

/// A study as its config file describes it (`platoon-study/1`). Defaults: the paper's study.
struct StudyConfig {
  std::string name = "paper";
  std::string network = "paper";          ///< "paper" or "random"
  int nodes = 13;                         ///< random trees
  std::vector<int> vehicles = {10};
  std::vector<double> alphas;             ///< default 0, 100, ..., 1500
  std::uint64_t first_seed = 1;
  int seeds = 100;
  double window = 500;
  std::shared_ptr<const SavingModel> saving;        ///< default follower kp = 5e-5
  std::shared_ptr<const DeviationCost> deviation;   ///< default linear kt = 0.015
  std::vector<std::string> solvers = {"best-response", "cooperative-local", "enumerate", "potential-max", "optimum"};
  Limits limits;                          ///< per solve; default 60 s
  bool force = false;                     ///< accept an estimated workload above the cap
  std::string instances_dir;              ///< non-empty: solve these files instead of generating
  /// The paper's convergence example for the evolution figure (0 vehicles: none).
  int example_vehicles = 5;
  double example_alpha = 15000;
  std::uint64_t example_seed = 1854;

  StudyConfig();
};

/// Parses a config; unknown or invalid keys are rejected by name (InvalidInput).
StudyConfig parse_study_config(const std::string& text);

struct StudyRun {
  std::string output_dir = "study-out";
  int threads = 0;                             ///< 0: every core
  const std::atomic<bool>* cancel = nullptr;   ///< Ctrl-C
  std::ostream* progress = nullptr;            ///< a terminal to draw a progress bar on, or null
};

struct StudyOutcome {
  std::size_t rows = 0;          ///< rows in runs.csv now
  std::size_t resumed = 0;       ///< rows found from an earlier run
  std::size_t limit_rows = 0;    ///< rows whose solver hit a limit
  bool interrupted = false;
  double seconds = 0;
};

/// Runs the study into run.output_dir: runs.csv (one row per instance x solver, appended
/// and flushed as each finishes, in a fixed order whatever the thread count), then
/// summary.csv, summary.md and evolution.csv. A rerun into the same directory resumes.
StudyOutcome run_study(const StudyConfig& config, const StudyRun& run);

/// The header of runs.csv.
const std::vector<std::string>& runs_columns();

}  // namespace platoon
