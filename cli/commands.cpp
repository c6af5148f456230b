#include "cli/commands.hpp"

#include <cstdio>
#include <filesystem>
#include <iomanip>
#include <sstream>

#include <unistd.h>

#include "model/errors.hpp"
#include "model/game_state.hpp"
#include "model/json_reader.hpp"
#include "model/nfg_export.hpp"
#include "solvers/registry.hpp"
#include "solvers/report_format.hpp"
#include "solvers/solution_json.hpp"
#include "study/ranks.hpp"
#include "study/study.hpp"
#include "study/worst_case.hpp"

namespace platoon::cli {
namespace fs = std::filesystem;
namespace {

/// The vehicles, their departures and utilities, the platoons and the figures (units: s, $).
/// With fleet owners as players, each truck's owner is listed and Φ is named for what it is:
/// the vehicles' potential, since the fleet game has none.
void profile_text(const Game& game, const Profile& profile, const Evaluation& ev, std::ostream& out,
                  bool fleet_players = false) {
  out << "vehicle  " << (fleet_players ? "owner     " : "")
      << "destination  preferred (s)  departure (s)  utility ($)\n";
  for (int i = 0; i < game.vehicle_count(); ++i) {
    const Vehicle& v = game.vehicle(i);
    out << std::left << std::setw(9) << v.id;
    if (fleet_players) out << std::setw(10) << (v.fleet.empty() ? "(itself)" : v.fleet);
    out << std::setw(13) << game.network().node_name(v.destination) << std::right << std::setprecision(1)
        << std::setw(13) << v.preferred << std::setw(15) << game.slot_time(profile[static_cast<std::size_t>(i)])
        << std::setprecision(4) << std::setw(13) << ev.utilities[static_cast<std::size_t>(i)] << "\n";
  }
  out << "\nplatoons\n";
  if (ev.platoons.empty()) out << "  (none: every vehicle leaves alone)\n";
  for (const Platoon& p : ev.platoons) {
    out << "  at " << std::setprecision(1) << game.slot_time(p.slot) << " s:";
    for (int i : p.vehicles) out << " " << game.vehicle(i).id;
    out << "\n";
  }
  out << std::setprecision(4) << "\nwelfare " << ev.welfare << " $ = fuel saving " << ev.fuel_saving
      << " $ - deviation cost " << ev.deviation_cost << " $\n"
      << (fleet_players ? "potential of the vehicles' game " : "potential ") << ev.potential << " $"
      << (fleet_players ? " (the fleets' game is not a potential game)" : "") << "\nnon-platooning share "
      << ev.non_platooning_share << "\n";
}

/// A readable report of one solution, for people rather than scripts: what the solver
/// computed (its report's own figures, the bound, why it stopped), then the profile.
std::string text_report(const Game& game, const SolverEntry& solver, const Result& result) {
  const Evaluation ev = evaluate(game, result.profile);
  std::ostringstream out;
  out << std::fixed;
  out << "instance " << game.instance().name << ": " << game.vehicle_count() << " vehicles, " << game.slot_count()
      << " slots\n";
  out << "solver   " << solver.name << " -> " << to_string(result.status) << " in " << std::setprecision(3)
      << result.stats.seconds << " s";
  if (result.stats.rounds > 0) out << ", " << result.stats.rounds << " rounds, " << result.stats.moves << " moves";
  if (result.stats.nodes > 0) out << ", " << result.stats.nodes << " nodes";
  out << "\n";
  if (result.status == Status::limit_reached) out << "stopped  " << result.message << "\n";
  if (result.bound && solver.maximises != Maximises::nothing) {
    const bool welfare = solver.maximises == Maximises::welfare;
    const double value = welfare ? ev.welfare : ev.potential;
    out << std::setprecision(4) << "bound    " << (welfare ? "W" : "potential") << " <= " << *result.bound
        << " $ (this profile: " << value << " $, gap " << std::setprecision(3)
        << 100.0 * (*result.bound - value) / std::max(1e-12, std::abs(*result.bound)) << " %)\n";
  }
  if (result.report) result.report->write_text(game, out);
  out << "\n";
  profile_text(game, result.profile, ev, out, solver.fleet_players);
  if (!result.trace.empty()) {
    out << "\nmoves (round: vehicle from -> to, potential after)\n";
    for (const Move& m : result.trace) {
      out << "  " << m.round << ": " << game.vehicle(m.vehicle).id << " " << std::setprecision(1)
          << game.slot_time(m.from) << " -> " << game.slot_time(m.to) << std::setprecision(4) << ", " << m.potential
          << "\n";
    }
  }
  return out.str();
}

}  // namespace

int run_generate(const GenerateArgs& args, std::ostream& out) {
  if (args.nodes_given && args.options.network == "paper") {
    throw InvalidInput("--nodes", "applies to --network random only (the paper's network has 13 nodes)");
  }
  if (args.split_given && args.options.fleets == 0) throw InvalidInput("--fleet-split", "applies with --fleets K only");
  out << instance_to_json(generate_instance(args.options));
  return 0;
}

int run_solve(const SolveArgs& args, std::ostream& out, const std::atomic<bool>* cancel) {
  const SolverEntry& solver = require_solver(args.solver, "--solver");
  Options options = args.options;
  options.values = args.flags.values_for(solver);  // checked before the file is read
  options.limits.memory_bytes = static_cast<std::size_t>(args.memory_mib * 1024 * 1024);
  const Game game(load_instance(args.file));
  Hooks hooks;
  hooks.cancel = cancel;
  const Result result = solver.solve(game, options, hooks);
  const std::string text = args.format == "text"
                               ? text_report(game, solver, result)
                               : solution_to_json(game, solver.name, result, args.options.trace).dump(2) + "\n";
  out << text;
  return result.status == Status::limit_reached ? 3 : 0;
}

int run_evaluate(const EvaluateArgs& args, std::ostream& out) {
  const Game game(load_instance(args.instance));
  const std::string text = read_text_file(args.solution, kMaxInstanceBytes);  // names the file itself
  Profile profile;
  try {
    profile = parse_solution_profile(game, text);
  } catch (const InvalidInput& e) {
    throw InvalidInput(args.solution + ": " + e.path(), e.reason());
  }
  if (args.format == "text") {
    const std::vector<Improvement> better = improvements(game, profile);
    std::ostringstream text_out;
    text_out << std::fixed << "instance " << game.instance().name << ": " << game.vehicle_count() << " vehicles\n"
             << (better.empty() ? "an equilibrium: no vehicle gains more than 1e-9 $ by moving\n"
                                : "not an equilibrium:\n");
    for (const Improvement& imp : better) {
      text_out << std::setprecision(1) << "  vehicle " << game.vehicle(imp.vehicle).id << " gains "
               << std::setprecision(6) << imp.gain << " $ by moving from "
               << game.slot_time(profile[static_cast<std::size_t>(imp.vehicle)]) << " s to " << game.slot_time(imp.slot)
               << " s\n";
    }
    text_out << "\n";
    profile_text(game, profile, evaluate(game, profile), text_out);
    out << text_out.str();
    return 0;
  }
  out << evaluation_to_json(game, profile).dump(2) << "\n";
  return 0;
}

int run_list_solvers(std::ostream& out, const std::string& format) {
  if (format == "markdown") {
    out << "# Solver options\n\nGenerated from the registry by `platoon solvers --format markdown`: the options each\n"
           "solver takes, as `--NAME VALUE` or `--option NAME=VALUE` of `platoon solve`, under `\"options\"` of a\n"
           "study config's solver entry, or as keywords of `platoon.solve` (`-` written as `_`). The limits\n"
           "`--time-limit`, `--node-limit` and `--memory-limit` are shared by every solver.\n";
    for (const SolverEntry& e : registered_solvers()) {
      out << "\n## " << e.name << "\n\n" << e.description << ".";
      if (e.exact) out << " Exact: its answer is proven (`optimal`) unless a limit stops it.";
      out << "\n\n" << options_markdown(e);
    }
    return 0;
  }
  for (const SolverEntry& e : registered_solvers()) {
    out << e.name << ": " << e.description << "\n" << describe_options(e) << "\n";
  }
  out << "Give an option as --NAME VALUE or --option NAME=VALUE to `platoon solve`, or under\n"
         "\"options\" of a study config's solver entry.\n";
  return 0;
}

void print_solver_options(const std::string& name, std::ostream& out) {
  const SolverEntry& solver = require_solver(name, "--solver");
  out << "\nOptions of solver " << solver.name << " (" << solver.description << "):\n" << describe_options(solver);
}

}  // namespace platoon::cli

namespace platoon::cli {

int run_export_nfg(const std::string& file, const std::string& output, bool rational, std::ostream& out) {
  const Game game(load_instance(file));
  std::ostringstream text;  // complete before anything reaches stdout or the file
  try {
    write_nfg(game, text, kMaxNfgPayoffs, rational);
  } catch (const InvalidInput& e) {
    throw InvalidInput(file + ": " + e.path(), e.reason());
  }
  if (!output.empty()) {
    write_atomically(output, text.str());
    return 0;
  }
  out << text.str();
  return 0;
}

}  // namespace platoon::cli

namespace platoon::cli {

namespace {

std::string shard_words(const StudyShard& shard) {
  return "shard " + std::to_string(shard.index) + "/" + std::to_string(shard.count);
}

/// A distributed run's balance: what each rank solved and the busiest rank's share.
void print_loads(const StudyOutcome& outcome, const Ranks& ranks, std::ostream& err) {
  double total = 0, busiest = 0;
  for (const RankLoad& load : outcome.loads) {
    total += load.seconds;
    busiest = std::max(busiest, load.seconds);
  }
  err << "platoon study: " << outcome.loads.size() << " MPI ranks (" << ranks.library() << "); solve time per rank:";
  for (std::size_t r = 0; r < outcome.loads.size(); ++r) {
    err << (r ? "," : "") << " " << r << ": " << format_number(outcome.loads[r].seconds) << " s ("
        << outcome.loads[r].rows << " rows)";
  }
  if (total > 0) {
    char share[32];
    std::snprintf(share, sizeof share, "%.3f", busiest / total);
    err << "; busiest rank's share " << share << " (ideal " << format_number(1.0 / static_cast<double>(ranks.size()))
        << ")";
  }
  err << "\n";
}

}  // namespace

int run_search_command(const SearchArgs& args, std::ostream& err, const std::atomic<bool>* cancel) {
  SearchConfig config;
  if (!args.config.empty()) {
    try {
      config = parse_search_config(read_text_file(args.config, std::size_t{16} << 20));
    } catch (const InvalidInput& e) {
      throw InvalidInput(args.config + ": " + e.path(), e.reason());
    }
  } else {
    config = parse_search_config("{}");
  }
  SearchRunOptions run;
  run.output_dir = args.output;
  run.threads = args.threads;
  run.cancel = cancel;
  run.log = &err;
  const SearchOutcome outcome = run_search(config, run);
  if (outcome.interrupted) {
    err << "platoon search-worst: interrupted; nothing written\n";
    return 130;
  }
  err << "platoon search-worst: " << outcome.runs.size() << " runs in " << outcome.seconds << " s; "
      << (fs::path(args.output) / "summary.md").string() << "\n";
  if (args.plots) (void)draw_plots(args.output, err, "plot_search.py", "platoon search-worst");
  return 0;
}

int run_study_command(const StudyArgs& args, std::ostream& err, const std::atomic<bool>* cancel) {
  Ranks& ranks = Ranks::world();
  StudyConfig config;
  StudyRun run;
  // Every rank reads the config; a rank that cannot stops them all (rank 0 says why).
  ranks.agree([&] {
    if (!args.config.empty()) {
      try {
        config = parse_study_config(read_text_file(args.config, std::size_t{16} << 20));
      } catch (const InvalidInput& e) {
        throw InvalidInput(args.config + ": " + e.path(), e.reason());
      }
    }
    if (!args.shard.empty()) run.shard = parse_shard(args.shard);
  });
  if (!args.instances.empty()) {
    config.instances_dir = args.instances;
    if (args.config.empty()) config.name = fs::path(args.instances).filename().string();
  }
  if (args.skip_bad_files) config.skip_bad_files = true;
  if (ranks.rank() == 0 && args.fresh) {
    const std::size_t removed = clear_study_directory(args.output);
    if (removed > 0)
      err << "platoon study: --fresh: removed " << removed << " files of an earlier run from " << args.output << "\n";
  } else if (ranks.rank() == 0 && holds_study_rows(args.output)) {
    err << "platoon study: resuming the study in " << args.output
        << " (its rows whose instance, options and program match are kept; --fresh starts afresh)\n";
  }
  config.warnings = &err;
  run.output_dir = args.output;
  run.threads = args.threads;
  run.cancel = cancel;
  run.progress = ::isatty(STDERR_FILENO) ? &err : nullptr;
  run.ranks = &ranks;
  const StudyOutcome outcome = run_study(config, run);
  if (ranks.rank() != 0) return 0;
  const std::string runs = (fs::path(args.output) / "runs.csv").string();
  if (outcome.interrupted) {
    err << "platoon study: interrupted with " << outcome.kept << " of " << outcome.planned << " rows done and kept ("
        << runs << " holds the first " << outcome.rows
        << " in order, landed.csv all of them). Run the same command again to resume.\n";
    return 130;
  }
  if (outcome.changed > 0) {
    err << "platoon study: recomputed " << outcome.changed
        << " earlier rows whose instance, solver options or limits changed\n";
  }
  if (outcome.reprogrammed > 0) {
    err << "platoon study: recomputed " << outcome.reprogrammed
        << " earlier rows written by another build of platoon (program " << program_version() << " now)\n";
  }
  err << "platoon study: " << (run.shard.active() ? shard_words(run.shard) + ": " : "") << outcome.rows << " rows in "
      << runs << " (" << outcome.resumed << " resumed, " << outcome.limit_rows << " stopped by a limit) in "
      << outcome.seconds << " s\n";
  if (!outcome.loads.empty()) print_loads(outcome, ranks, err);
  if (run.shard.active()) {
    err << "platoon study: when all " << run.shard.count
        << " shards are done, join them with `platoon merge DIR... --output DIR` (summaries and plots come from the "
           "merged directory)\n";
    return 0;
  }
  const bool plotted = args.plots && draw_plots(args.output, err);
  err << "platoon study: results in " << (fs::path(args.output) / "").string() << " (runs.csv, summary.csv, summary.md"
      << (fs::exists(fs::path(args.output) / "evolution.csv") ? ", evolution.csv" : "")
      << (plotted ? ", plots; plots.json says what each shows" : "") << ")\n";
  return 0;
}

int run_merge(const MergeArgs& args, std::ostream& err) {
  const MergeOutcome outcome = merge_shards(args.shards, args.output);
  err << "platoon merge: " << outcome.shards << " shards, " << outcome.rows << " rows in "
      << (fs::path(args.output) / "runs.csv").string() << "\n";
  const bool plotted = args.plots && draw_plots(args.output, err);
  err << "platoon merge: results in " << (fs::path(args.output) / "").string() << " (runs.csv, summary.csv, summary.md"
      << (fs::exists(fs::path(args.output) / "evolution.csv") ? ", evolution.csv" : "")
      << (plotted ? ", plots; plots.json says what each shows" : "") << ")\n";
  return 0;
}

}  // namespace platoon::cli
