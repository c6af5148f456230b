// The `logit` solver: its options, its report and the entry point.
#include "solvers/logit/logit.hpp"

#include <cerrno>
#include <cstdlib>
#include <sstream>

#include "model/errors.hpp"
#include "model/subgames.hpp"
#include "solvers/best_response/best_response.hpp"
#include "solvers/report_format.hpp"

namespace platoon {
namespace {

/// One point of a branch whose flat layout is `vehicles`' slots in that order, with their
/// probabilities when `listed`.
nlohmann::ordered_json point_json(const Game& game, const std::vector<int>& vehicles, const QrePoint& p, bool listed) {
  nlohmann::ordered_json point{
      {"lambda", p.lambda}, {"expected_welfare", p.welfare}, {"expected_potential", p.potential},
      {"regret", p.regret}, {"residual", p.residual},        {"requested", p.requested}};
  if (!listed || p.p.empty()) return point;  // a thinned point (QreSettings::listed_probabilities)
  nlohmann::ordered_json probabilities = nlohmann::ordered_json::object();
  auto first = p.p.begin();
  for (int i : vehicles) {
    const auto last = first + game.action_count(i);
    probabilities[game.vehicle(i).id] = std::vector<double>(first, last);
    first = last;
  }
  point["probabilities"] = probabilities;
  return point;
}

/// A branch's points: every one with its probabilities while `all`, otherwise only the
/// requested ones and the last.
nlohmann::ordered_json points_json(const Game& game, const std::vector<int>& vehicles,
                                   const std::vector<QrePoint>& points, bool all) {
  nlohmann::ordered_json out = nlohmann::ordered_json::array();
  for (std::size_t k = 0; k < points.size(); ++k) {
    const QrePoint& p = points[k];
    out.push_back(point_json(game, vehicles, p, all || p.requested || k + 1 == points.size()));
  }
  return out;
}

class LogitReport : public SolverReport {
 public:
  LogitReport(std::string engine, QreBranch branch, bool settled_by_sweeps)
      : engine_(std::move(engine)), branch_(std::move(branch)), settled_by_sweeps_(settled_by_sweeps) {}

  void write_json(const Game& game, nlohmann::ordered_json& solution) const override {
    const QreBranch& b = branch_;
    nlohmann::ordered_json out;
    out["engine"] = engine_;
    out["ended"] = b.ended;
    out["limit"] = b.end_is_equilibrium ? "pure" : "mixed";
    out["selected_by"] = settled_by_sweeps_ ? "best-response sweeps from the most likely profile" : "the branch";
    out["end_lambda"] = b.points.empty() ? 0.0 : b.points.back().lambda;
    out["payoff_range"] = b.payoff_range;
    out["steps"] = b.steps;
    out["turning_points"] = b.turning_points;
    if (engine_ == "path") {
      out["newton_iterations"] = b.newton_iterations;
      out["umfpack_fallbacks"] = b.solver_fallbacks;
      out["band_fallbacks"] = b.band_fallbacks;
      out["retreats"] = b.retreats;
      out["retraced_steps"] = b.retraced_steps;
      out["sign_rejections"] = b.sign_rejections;
      out["branch_points"] = b.branch_points;
    } else {
      out["ipopt_iterations"] = b.newton_iterations;
      out["polished"] = b.polished;
      out["jumps"] = b.jumps;
    }
    nlohmann::ordered_json settled = nlohmann::ordered_json::object();
    for (std::size_t i = 0; i < b.settled.size(); ++i) settled[game.vehicle(static_cast<int>(i)).id] = b.settled[i];
    out["settled"] = settled;
    // Each vehicle's slots (departure times, s), in the order of its probabilities.
    nlohmann::ordered_json slots = nlohmann::ordered_json::object();
    for (int i = 0; i < game.vehicle_count(); ++i) {
      std::vector<double> times;
      for (int a = game.first_slot(i); a <= game.last_slot(i); ++a) times.push_back(game.slot_time(a));
      slots[game.vehicle(i).id] = times;
    }
    out["slots"] = slots;
    std::vector<int> everyone(static_cast<std::size_t>(game.vehicle_count()));
    for (int i = 0; i < game.vehicle_count(); ++i) everyone[static_cast<std::size_t>(i)] = i;
    // Every point's probabilities while the branch (or all sub-games' branches together)
    // hold no more than listed_probabilities numbers.
    double numbers = b.subgames.empty() ? static_cast<double>(b.points.size()) * b.mix_size : 0.0;
    double limit = b.listed_probabilities;
    for (const QreBranch& part : b.subgames) {
      numbers += static_cast<double>(part.points.size()) * part.mix_size;
      limit = part.listed_probabilities;
    }
    const bool all = numbers <= limit;
    out["points"] = points_json(game, everyone, b.points, all || !b.subgames.empty());
    if (!b.message.empty()) out["message"] = b.message;
    if (!b.subgames.empty()) {
      nlohmann::ordered_json parts = nlohmann::ordered_json::array();
      for (std::size_t c = 0; c < b.subgames.size(); ++c) {
        const QreBranch& part = b.subgames[c];
        const std::vector<int>& vehicles = b.subgame_vehicles[c];
        nlohmann::ordered_json ids = nlohmann::ordered_json::array();
        for (int i : vehicles) ids.push_back(game.vehicle(i).id);
        parts.push_back({{"vehicles", ids},
                         {"ended", part.ended},
                         {"end_lambda", part.points.empty() ? 0.0 : part.points.back().lambda},
                         {"steps", part.steps},
                         {"turning_points", part.turning_points},
                         {"newton_iterations", part.newton_iterations},
                         {"points", points_json(game, vehicles, part.points, all)}});
      }
      out["subgames"] = parts;
    }
    solution["logit"] = out;
  }

  std::vector<std::string> csv_cells(const Game&) const override {
    const QreBranch& b = branch_;
    return {b.points.empty() ? "" : format_number(b.points.back().lambda), std::to_string(b.steps),
            std::to_string(b.turning_points)};
  }

  void write_text(const Game&, std::ostream& out) const override {
    const QreBranch& b = branch_;
    if (engine_ == "path") {
      out << "logit branch  " << b.steps << " steps, " << b.turning_points << " turning points, " << b.newton_iterations
          << " Newton iterations";
      if (b.retreats > 0) {
        out << ", " << b.retreats << " loops left by going back (" << b.retraced_steps << " steps dropped)";
      }
      if (b.sign_rejections > 0) out << ", " << b.sign_rejections << " steps across two sheets retried";
      if (b.branch_points > 0) out << ", " << b.branch_points << " branch points crossed";
      if (!b.subgames.empty()) {
        std::size_t largest = 0;
        for (const std::vector<int>& vehicles : b.subgame_vehicles) largest = std::max(largest, vehicles.size());
        out << ", over " << b.subgames.size() << " independent sub-games traced one by one (the largest " << largest
            << " vehicles)";
      }
      out << "\n";
    } else {
      out << "logit grid    " << b.steps << " lambdas by Ipopt, " << b.newton_iterations << " Ipopt iterations, "
          << b.polished << " answers polished by Newton, " << b.jumps << " jumps\n";
    }
    if (b.points.empty()) return;
    const QrePoint& end = b.points.back();
    out << "end           lambda = " << format_number(end.lambda) << " 1/$, regret " << format_number(end.regret)
        << " $ (" << format_number(b.payoff_range) << " $ payoff range), E[W] = " << format_number(end.welfare)
        << " $\n";
    if (!b.ended) {
      out << "not ended     " << b.message << "\n";
      return;
    }
    out << "selected      "
        << (b.end_is_equilibrium ? "the most likely profile, a pure NE (checked exactly)"
                                 : "the branch ends at a mixed NE; departures: best-response sweeps from its most "
                                   "likely profile")
        << "\n";
    for (const QrePoint& p : b.points) {
      if (!p.requested) continue;
      out << "lambda " << format_number(p.lambda) << ": E[W] = " << format_number(p.welfare)
          << " $, E[Phi] = " << format_number(p.potential) << " $, regret " << format_number(p.regret) << " $\n";
    }
  }

  std::vector<Profile> claimed_equilibria() const override {
    if (branch_.ended && branch_.end_is_equilibrium) return {branch_.end_profile};
    return {};
  }

  static std::vector<std::string> csv_columns() { return {"logit_lambda", "logit_steps", "logit_turning_points"}; }

 private:
  std::string engine_;
  QreBranch branch_;
  bool settled_by_sweeps_;
};

std::vector<double> parse_lambdas(const std::string& text) {
  std::vector<double> out;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    errno = 0;
    char* end = nullptr;
    const double x = std::strtod(item.c_str(), &end);
    if (item.empty() || *end != '\0' || errno != 0 || !(x >= 0) || !std::isfinite(x)) {
      throw InvalidInput("lambdas", "must be comma-separated finite numbers >= 0, got \"" + item + "\"");
    }
    out.push_back(x);
  }
  return out;
}

Result solve_logit(const Game& game, const Options& options, const Hooks& hooks) {
  StopWatch watch(options.limits, hooks.cancel);
  QreSettings settings;
  settings.lambdas = parse_lambdas(options.values.get_string("lambdas"));
  settings.max_lambda = options.values.get_real("max-lambda");
  settings.end_regret = options.values.get_real("end-regret");
  settings.first_step = options.values.get_real("first-step");
  settings.max_step = options.values.get_real("max-step");
  settings.grid_first = options.values.get_real("grid-first");
  settings.grid_ratio = options.values.get_real("grid-ratio");
  const std::string engine = options.values.get_string("engine");
  settings.slot_blocks = options.values.get_string("linear-solver") == "slot-blocks";
  const std::string subgames = options.values.get_string("subgames");
  if (subgames == "separate" && engine != "path") {
    throw InvalidInput("subgames", "separate needs engine path (the ipopt engine traces the game as a whole)");
  }
  const MixedGame mixed(game);
  // auto keeps the whole path where lambdas are requested: it reports every crossing of
  // each, where the sub-games' product gives the first.
  const bool separate = subgames == "separate" || (subgames == "auto" && engine == "path" && settings.lambdas.empty());
  const std::vector<std::vector<int>> groups = separate ? independent_subgames(game) : std::vector<std::vector<int>>{};
#ifdef PLATOON_WITH_IPOPT
  QreBranch branch = engine == "ipopt"   ? maximise_qre_grid(mixed, settings, watch)
                     : groups.size() > 1 ? trace_qre_subgames(mixed, groups, settings, watch)
                                         : trace_qre_branch(mixed, settings, watch);
#else
  QreBranch branch =
      groups.size() > 1 ? trace_qre_subgames(mixed, groups, settings, watch) : trace_qre_branch(mixed, settings, watch);
#endif
  Result result;
  bool swept = false;
  if (branch.ended && branch.end_is_equilibrium) {
    result.status = Status::equilibrium;
    result.profile = branch.end_profile;
  } else if (branch.ended) {
    const Result swept_to = sweep_dynamics(game, Objective::utility, watch, &branch.end_profile);
    result.profile = swept_to.profile;
    swept = true;
    if (swept_to.status == Status::limit_reached) {
      mark_stopped(result, watch, " (in the sweeps from the branch's end)");
    } else {
      result.status = Status::equilibrium;
    }
  } else {
    result.status = Status::limit_reached;
    result.stop = branch.stop == StopReason::none ? StopReason::path_lost : branch.stop;
    result.message = branch.message;
    result.profile = branch.end_profile.empty() ? game.preferred_profile() : branch.end_profile;
  }
  result.stats.nodes = watch.nodes();
  result.stats.rounds = branch.steps;
  result.stats.seconds = watch.seconds();
  result.report = std::make_shared<LogitReport>(engine, std::move(branch), swept);
  return result;
}

}  // namespace

SolverEntry logit_solver() {
  SolverEntry entry;
  entry.name = "logit";
  entry.description = "the principal branch of logit (quantal response) equilibria and the pure NE it selects";
  entry.profile_is_equilibrium = true;
  using Type = OptionSpec::Type;
  entry.options = {
      {"engine",
#ifdef PLATOON_WITH_IPOPT
       "path: predictor-corrector continuation, linear systems by UMFPACK; ipopt: the entropy-regularised "
       "potential maximised by Ipopt on a grid of lambdas, warm-started",
#else
       "path: predictor-corrector continuation, linear systems by UMFPACK (this build has no ipopt)",
#endif
       Type::choice,
       std::string("path"),
       0,
       0,
#ifdef PLATOON_WITH_IPOPT
       {"path", "ipopt"}},
#else
       {"path"}},
#endif
      {"lambdas",
       "report the branch exactly at these lambdas (1/$, comma-separated)",
       Type::text,
       std::string(""),
       0,
       0,
       {}},
      {"subgames",
       "separate: each independent sub-game's branch traced alone, the whole branch's points made of theirs "
       "(lambda 0, each requested lambda's first crossing, the end; path only); together: the whole game's "
       "system at once (every crossing of a requested lambda); auto: separate with engine path unless lambdas "
       "are requested",
       Type::choice,
       std::string("auto"),
       0,
       0,
       {"auto", "separate", "together"}},
      {"linear-solver",
       "path: slot-blocks (each slot's block by dense LU, then one unknown per vehicle; UMFPACK where a block is "
       "nearly singular) or umfpack (the whole bordered system by UMFPACK, for comparison)",
       Type::choice,
       std::string("slot-blocks"),
       0,
       0,
       {"slot-blocks", "umfpack"}},
      {"max-lambda", "stop (lambda-limit) when lambda passes this before the end", Type::real, 1e12, 0, 1e300, {}},
      {"end-regret",
       "end when the mixed regret is below this share of the payoff range and the most likely "
       "profile is a pure NE",
       Type::real,
       1e-8,
       0,
       1,
       {}},
      {"first-step", "the first step's arclength (path)", Type::real, 0.03, 1e-9, 1e6, {}},
      {"max-step", "the longest step's arclength (path)", Type::real, 1e6, 1e-9, 1e300, {}},
      {"grid-first", "the first lambda of the grid after 0 (ipopt)", Type::real, 0.01, 1e-12, 1e300, {}},
      {"grid-ratio", "the ratio of consecutive lambdas of the grid (ipopt)", Type::real, 1.25, 1.0001, 1e6, {}}};
  entry.csv_columns = LogitReport::csv_columns();
  entry.entry = solve_logit;
  return entry;
}

}  // namespace platoon
