#pragma once
/// Worst-case instance search (`platoon search-worst`): an experiment over instances, not a
/// solver of one game. Each evaluation builds one instance from a point of a box (preferred
/// times, window, kp, kt, edge lengths) and measures, exactly, how much welfare a solution
/// concept loses on it; global derivative-free algorithms (NLopt) and uniform random
/// sampling look for the point that loses most.

#include <atomic>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "model/game.hpp"
#include "model/instance.hpp"
#include "solvers/solver.hpp"

namespace platoon {

/// What an evaluation measures; each is a share of welfare lost, in [0, 1] when defined.
enum class LossMeasure {
  stability,      ///< (W* - W(best NE)) / W*: the price of stability as a loss
  cooperative,    ///< (W* - W(cooperative local search)) / W*
  dynamics,       ///< (W(best NE) - W(Algorithm 1's end)) / W(best NE)
  potential_max,  ///< (W* - W(the potential-max solver's profile)) / W*
  anarchy,        ///< (W* - W(worst NE)) / W*: trivially 1 (docs/guide/worst-case.md), offered for checking
};
/// "stability-loss", "cooperative-loss", "dynamics-loss", "potential-max-loss", "anarchy-loss".
std::string to_string(LossMeasure measure);
/// Every measure, in the order above.
const std::vector<LossMeasure>& loss_measures();

/// One evaluation: the loss, or why the instance has none (its denominator is not
/// positive, or a solver stopped at a limit).
struct LossValue {
  std::optional<double> value;
  std::string skipped;  ///< the reason when !value
};

/// The loss of `measure` on `game`, each solve exact and under `limits`. Denominators at
/// or below SPEC's tolerance (1e-9 $) are skipped.
LossValue measure_loss(const Game& game, LossMeasure measure, const Limits& limits = {});

/// A decision variable's box; min == max fixes it.
struct VariableBox {
  double min = 0;
  double max = 0;
  bool free() const { return max > min; }
};

/// A worst-case search as its config describes it (`platoon-search/1`). Defaults: the
/// paper's set-up with the preferred times free in [0, 1500].
struct SearchConfig {
  std::string name = "worst";
  std::string network = "paper";  ///< "paper", "random" (a tree drawn by `seed`) or "given"
  int nodes = 13;                 ///< random trees
  std::optional<RoadTree> tree;   ///< network "given": the config's own tree
  std::vector<int> vehicles = {2, 3, 4, 5, 6, 7, 8};
  std::uint64_t seed = 1;  ///< destinations, random trees and every algorithm's stream
  /// Destinations by node name, truck k taking destinations[k % size]; empty: drawn by seed.
  std::vector<std::string> destinations;
  std::vector<LossMeasure> objectives = {LossMeasure::stability, LossMeasure::cooperative, LossMeasure::dynamics,
                                         LossMeasure::potential_max};
  VariableBox times{0, 1500};
  VariableBox window{500, 500};
  VariableBox kp{5e-5, 5e-5};
  VariableBox kt{0.015, 0.015};
  /// Every edge's length in metres; unset (min = max = 0): the tree's own lengths, fixed.
  VariableBox lengths{0, 0};
  /// By NLopt's names (DIRECT-L, CRS2-LM, ISRES, MLSL, ESCH) and "random".
  std::vector<std::string> algorithms = {"DIRECT-L", "CRS2-LM", "ISRES", "MLSL", "ESCH", "random"};
  std::string local = "Sbplx";      ///< MLSL's local algorithm and the polish: Sbplx, COBYLA, Nelder-Mead
  double polish_share = 0.1;        ///< of each NLopt run's budget, spent polishing its best point
  std::int64_t evaluations = 2000;  ///< per algorithm, objective and N (all its starts together)
  int starts = 1;                   ///< independent starts per algorithm, spread over the threads
  double time_limit = 0;            ///< seconds per start; 0: none (then runs are reproducible)
  Limits solve_limits{10, 0};       ///< per exact solve inside one evaluation
};

/// Parses a config; unknown keys and bad values are InvalidInput naming the key.
SearchConfig parse_search_config(const std::string& text);
nlohmann::ordered_json search_config_to_json(const SearchConfig& config);

/// Whether this build has the NLopt algorithms (CMake option PLATOON_WITH_NLOPT).
bool nlopt_available();

/// The instances a search ranges over: one fixed set of trucks (destinations) for one N,
/// and the map from a point of the unit cube to an instance.
class InstanceBox {
 public:
  InstanceBox(const SearchConfig& config, int vehicles);
  /// Free variables: the N preferred times, then window, kp, kt and the edge lengths when free.
  int dimension() const { return static_cast<int>(boxes_.size()); }
  int vehicles() const { return vehicles_; }
  /// The instance at `unit` (each coordinate in [0, 1], mapped linearly onto its box).
  Instance instance(const std::vector<double>& unit) const;
  /// The names of the free variables, for the summary ("t3", "window", "kp", "len v2-v3").
  const std::vector<std::string>& variable_names() const { return names_; }

 private:
  Instance base_;
  std::vector<VariableBox> boxes_;
  std::vector<std::string> names_;
  const SearchConfig* config_;
  int vehicles_;
};

/// The best value an algorithm had after each evaluation that improved it.
struct SearchProgress {
  std::int64_t evaluation = 0;
  double seconds = 0;
  double best = 0;
};

/// One algorithm's search for one objective and N (all its starts).
struct SearchRun {
  LossMeasure objective = LossMeasure::stability;
  int vehicles = 0;
  std::string algorithm;
  std::int64_t evaluations = 0;  ///< done (starts together)
  std::int64_t skipped = 0;      ///< evaluations whose instance had no loss (see LossValue)
  std::string skip_example;      ///< one skip reason, for the summary
  double seconds = 0;            ///< wall time of its starts added up
  bool found = false;            ///< some evaluation had a value
  double best = 0;
  std::int64_t best_evaluation = 0;  ///< the evaluation (1-based, starts in order) that found it
  double best_seconds = 0;
  std::vector<double> best_point;  ///< in the unit cube
  bool time_limited = false;       ///< some start stopped at the time limit
  std::vector<SearchProgress> progress;
};

struct SearchRunOptions {
  std::string output_dir = "search-out";
  int threads = 0;  ///< 0: every core
  const std::atomic<bool>* cancel = nullptr;
  std::ostream* log = nullptr;  ///< one line per finished run, or null
};

struct SearchOutcome {
  std::vector<SearchRun> runs;  ///< objective-major, then N, then algorithm (config order)
  bool interrupted = false;
  double seconds = 0;
};

/// One algorithm's run on one box, its starts one after the other: the same run as
/// run_search's cell (public for the tests). Deterministic unless the time limit stops it.
SearchRun search_one(const SearchConfig& config, const InstanceBox& box, LossMeasure objective,
                     const std::string& algorithm, const std::atomic<bool>* cancel = nullptr);

/// Runs every objective x N x algorithm into options.output_dir: runs.csv (one row per
/// cell), progress.csv (each improvement), worst.csv and worst/<objective>-n<N>.json (the
/// worst instance found per objective and N, by any algorithm), summary.md and config.json.
/// Written only when the search finished (not when cancelled).
SearchOutcome run_search(const SearchConfig& config, const SearchRunOptions& options);

}  // namespace platoon
