// `platoon analyze dynamics`: reads the files, runs the Markov chain analyses of
// solvers/markov/, writes what they found.
#include <filesystem>
#include <iomanip>
#include <sstream>

#include "cli/commands.hpp"
#include "model/errors.hpp"
#include "model/json_reader.hpp"
#include "solvers/report_format.hpp"
#include "solvers/solution_json.hpp"
#include "study/study.hpp"
#if PLATOON_HAS_MARKOV
#include "solvers/markov/dynamics_report.hpp"
#include "solvers/markov/random_order.hpp"
#endif

namespace platoon::cli {
namespace fs = std::filesystem;

#if PLATOON_HAS_MARKOV
namespace {

Profile start_profile(const Game& game, const std::string& file) {
  if (file.empty()) return game.preferred_profile();
  const std::string text = read_text_file(file, kMaxInstanceBytes);
  try {
    return parse_solution_profile(game, text);
  } catch (const InvalidInput& e) {
    throw InvalidInput(file + ": " + e.path(), e.reason());
  }
}

std::string logit_text(const LogitDynamics& d) {
  std::ostringstream out;
  out << "logit-response dynamics: " << d.profiles << " profiles, " << d.transitions << " transitions, "
      << d.maximisers.size() << " potential maximiser(s), max Phi = " << format_number(d.potential_max) << " $\n";
  out << "    beta (1/$)   E[W] ($)   E[Phi] ($)   P(maximiser)   steps to a maximiser   |pi - closed form|\n";
  for (const LogitPoint& p : d.points) {
    out << std::setw(12) << format_number(p.beta);
    if (p.stationary_accurate) {
      out << std::setw(11) << std::setprecision(4) << std::fixed << p.expected_welfare << std::setw(13)
          << p.expected_potential << std::setw(15) << p.maximiser_probability << std::defaultfloat;
    } else {
      out << std::setw(39) << "(beyond double precision)";
    }
    out << std::setw(23) << std::setprecision(6);
    if (p.hitting_accurate) {
      out << p.hitting_time;
    } else {
      out << "(beyond precision)";
    }
    out << std::setw(21) << std::setprecision(2);
    if (p.stationary_accurate) {
      out << p.closed_form_gap;
    } else {
      out << "-";
    }
    if (p.method == LogitMethod::lu) {
      out << "   lu, rcond " << std::setprecision(1) << p.stationary_rcond << ", " << p.hitting_rcond << "\n";
    } else {
      out << "   reversible, balance " << std::setprecision(1) << p.balance_gap << ", " << to_string(p.hitting_solver);
      if (p.hitting_solver == HittingSolver::conjugate_gradients) {
        out << " (" << p.iterations << " steps, error " << p.hitting_error << ")";
      }
      out << "\n";
    }
  }
  if (d.stop != StopReason::none) out << "stopped: " << d.message << "\n";
  out << "\nReading the table: E[W] and E[Phi] are the stationary expectations of play with noise beta; "
         "P(maximiser) the stationary probability of a potential maximiser; \"steps to a maximiser\" the expected "
         "revisions from the start until play first reaches one; |pi - closed form| the largest difference between "
         "the computed stationary distribution and its closed form exp(beta Phi) / Z (near 1e-16: the two agree).\n"
         "How each beta was solved: \"reversible, balance B\": detailed balance held to B, so pi is the closed "
         "form, and the hitting times were solved by state-reduction or by conjugate gradients (\"k steps, error "
         "e\": e is the solve's relative residual; above about 1e-6 the steps column is not to be trusted: rerun "
         "with --method lu); \"lu, rcond r1, r2\": UMFPACK's factorisations of the two systems with their "
         "reciprocal condition numbers (below about 1e-12 the digits shown exceed what the solve resolves).\n"
         "\"(beyond double precision)\": at this beta the stationary probabilities span more than doubles resolve "
         "(some underflow to 0), so no figure is printed rather than a wrong one: use smaller betas; the figures at "
         "the betas that resolve still hold.\n";
  return out.str();
}

}  // namespace

DynamicsAnalysis analyze_dynamics(const Game& game, const Profile& start, const AnalyzeArgs& args,
                                  const std::atomic<bool>* cancel) {
  if (args.rule != "best" && args.rule != "better" && args.rule != "logit") {
    throw InvalidInput("rule", "expected best, better or logit, got \"" + args.rule + "\"");
  }
  if (args.method != "auto" && args.method != "lu" && args.method != "reversible") {
    throw InvalidInput("method", "expected auto, lu or reversible, got \"" + args.method + "\"");
  }
  for (double beta : args.betas) {
    if (!(beta >= 0) || beta > 1e6)
      throw InvalidInput("beta", "each beta must be in [0, 1e6], got " + format_number(beta));
  }
  if (args.max_states < 1 || args.max_states > 1'000'000'000) throw InvalidInput("max-states", "must be in [1, 1e9]");
  if (args.max_profiles < 1 || args.max_profiles > 1'000'000'000) {
    throw InvalidInput("max-profiles", "must be in [1, 1e9]");
  }
  const Limits limits = checked_limits(args.time_seconds, 0, args.memory_mib);
  StopWatch watch(limits, cancel);

  DynamicsAnalysis analysis;
  nlohmann::ordered_json& report = analysis.report;
  report["format"] = "platoon-dynamics/1";
  report["instance"] = game.instance().name;
  report["start"] = departures_json(game, start);
  if (args.rule == "logit") {
    LogitSettings settings;
    settings.max_profiles = args.max_profiles;
    settings.method = args.method == "lu"           ? LogitMethod::lu
                      : args.method == "reversible" ? LogitMethod::reversible
                                                    : LogitMethod::automatic;
    const LogitDynamics d = logit_dynamics(game, start, args.betas, settings, watch);
    write_logit_dynamics(game, d, report);
    analysis.text = logit_text(d);
    analysis.csv_name = "logit.csv";
    analysis.csv = logit_csv(d);
    analysis.stopped = d.stop != StopReason::none;
  } else {
    const RevisionRule rule = args.rule == "better" ? RevisionRule::better : RevisionRule::best;
    std::string note;
    const std::optional<double> potential_max = proven_potential_max(game, watch, note);
    const EndDistribution d = end_distribution(game, start, rule, args.max_states, potential_max, watch);
    write_end_distribution(game, d, report);
    if (!note.empty()) report["potential_max_note"] = note;
    std::ostringstream t;
    EndDistributionReport(d).write_text(game, t);
    analysis.text = t.str();
    analysis.csv_name = "end_points.csv";
    analysis.csv = end_points_csv(game, d);
    analysis.stopped = !d.complete;
  }
  report["seconds"] = watch.seconds();
  return analysis;
}

void write_dynamics_files(const DynamicsAnalysis& analysis, const std::string& dir, bool plots, std::ostream& err) {
  make_output_directory(dir);
  write_atomically((fs::path(dir) / "dynamics.json").string(), analysis.report.dump(2) + "\n");
  write_atomically((fs::path(dir) / analysis.csv_name).string(), analysis.csv);
  if (plots) draw_plots(dir, err, "plot_dynamics.py", "platoon analyze");
}

int run_analyze_dynamics(const AnalyzeArgs& args, std::ostream& out, std::ostream& err,
                         const std::atomic<bool>* cancel) {
  const Game game(load_instance(args.file));
  const Profile start = start_profile(game, args.start);
  DynamicsAnalysis analysis;
  try {
    analysis = analyze_dynamics(game, start, args, cancel);
  } catch (const InvalidInput& e) {
    throw InvalidInput("--" + e.path(), e.reason());
  }
  if (!args.output.empty()) write_dynamics_files(analysis, args.output, args.plots, err);
  out << (args.format == "text" ? analysis.text : analysis.report.dump(2) + "\n");
  return analysis.stopped ? 3 : 0;
}
#else
DynamicsAnalysis analyze_dynamics(const Game&, const Profile&, const AnalyzeArgs&, const std::atomic<bool>*) {
  throw InvalidInput("analyze", "this build has no Markov chain analyses (PLATOON_WITH_SUITESPARSE is OFF)");
}
void write_dynamics_files(const DynamicsAnalysis&, const std::string&, bool, std::ostream&) {
  throw InvalidInput("analyze", "this build has no Markov chain analyses (PLATOON_WITH_SUITESPARSE is OFF)");
}
int run_analyze_dynamics(const AnalyzeArgs&, std::ostream&, std::ostream&, const std::atomic<bool>*) {
  throw InvalidInput("analyze", "this build has no Markov chain analyses (PLATOON_WITH_SUITESPARSE is OFF)");
}
#endif

}  // namespace platoon::cli
