#include "solvers/markov/random_order.hpp"

#include "solvers/markov/dynamics_report.hpp"

#include <algorithm>
#include <cstdio>

#include "model/evaluation.hpp"
#include "solvers/best_response/best_response.hpp"
#include "solvers/exact/exact.hpp"
#include "solvers/report_format.hpp"

namespace platoon {
namespace {

constexpr std::size_t kEndsInText = 10;

std::string optional_number(const std::optional<double>& x) { return x ? format_number(*x) : ""; }

Result solve_random_order(const Game& game, const Options& options, const Hooks& hooks) {
  StopWatch watch(options.limits, hooks.cancel);
  const RevisionRule rule = options.values.get_string("rule") == "better" ? RevisionRule::better : RevisionRule::best;
  std::optional<double> potential_max;
  std::string note;
  if (options.values.get_bool("potential-max")) potential_max = proven_potential_max(game, watch, note);
  EndDistribution d = end_distribution(game, game.preferred_profile(), rule, options.values.get_integer("max-states"),
                                       potential_max, watch);
  Result result;
  result.stats.nodes = watch.nodes();
  if (!d.complete) {
    // Best response still gives an NE to report; the distribution's cells stay empty.
    StopWatch unlimited(Limits{0, 0, 0}, nullptr);
    result.profile = sweep_dynamics(game, Objective::utility, unlimited).profile;
    result.status = Status::limit_reached;
    result.stop = d.stop;
    result.message = d.message;
  } else {
    result.profile = d.most_likely() != nullptr ? d.most_likely()->profile : game.preferred_profile();
    result.status = Status::equilibrium;
    result.message = note;
  }
  result.stats.seconds = watch.seconds();
  result.report = std::make_shared<EndDistributionReport>(std::move(d));
  return result;
}

}  // namespace

std::optional<double> proven_potential_max(const Game& game, StopWatch& watch, std::string& note) {
  const Maximum maximum = maximise(game, ExactObjective::potential, watch);
  if (maximum.proven) return maximum.value;
  note = "the maximum of the potential is not known (" + maximum.message + ")";
  return std::nullopt;
}

void EndDistributionReport::write_json(const Game& game, nlohmann::ordered_json& solution) const {
  nlohmann::ordered_json members;
  write_end_distribution(game, distribution, members);
  solution["random_order"] = std::move(members);
}

std::vector<std::string> EndDistributionReport::csv_columns() {
  return {"reachable_profiles", "end_points",     "expected_welfare",  "expected_potential",
          "p_potential_max",    "expected_moves", "expected_revisions"};
}

std::vector<std::string> EndDistributionReport::csv_cells(const Game&) const {
  const EndDistribution& d = distribution;
  if (!d.complete) return {std::to_string(d.reachable), "", "", "", "", "", ""};
  return {std::to_string(d.reachable),
          std::to_string(d.ends.size() + d.cycles.size()),
          format_number(d.expected_welfare),
          format_number(d.expected_potential),
          optional_number(d.potential_max_probability),
          format_number(d.expected_moves),
          format_number(d.expected_revisions)};
}

void EndDistributionReport::write_text(const Game& game, std::ostream& out) const {
  const EndDistribution& d = distribution;
  out << "random-order " << to_string(d.rule) << " response: " << d.reachable << " reachable profiles\n";
  if (!d.complete) {
    out << "not solved: " << d.message << "\n";
    return;
  }
  out << "end points  " << d.ends.size() << " pure NE" << (d.cycles.empty() ? "" : ", and cycling sinks") << "\n";
  out << "expected    W = " << format_number(d.expected_welfare) << " $, Phi = " << format_number(d.expected_potential)
      << " $, " << format_number(d.expected_moves) << " moves, " << format_number(d.expected_revisions)
      << " revisions\n";
  if (d.potential_max_probability) {
    out << "P(ends at a potential maximiser) = " << format_number(*d.potential_max_probability) << "\n";
  }
  // The most likely ends; the rest are in the JSON and in end_points.csv.
  std::vector<const EndPoint*> order;
  for (const EndPoint& e : d.ends) order.push_back(&e);
  std::stable_sort(order.begin(), order.end(),
                   [](const EndPoint* a, const EndPoint* b) { return a->probability > b->probability; });
  // Ends of equal W and Phi are different profiles (trucks of one destination swapped, say):
  // each is shown with its departures so that none reads as a repeat.
  for (std::size_t k = 0; k < order.size() && k < kEndsInText; ++k) {
    out << "  p = " << format_number(order[k]->probability) << "  W = " << format_number(order[k]->welfare)
        << " $  Phi = " << format_number(order[k]->potential) << " $  departures (s):";
    for (int i = 0; i < game.vehicle_count(); ++i) {
      char time[32];
      std::snprintf(time, sizeof time, "%.1f", game.slot_time(order[k]->profile[static_cast<std::size_t>(i)]));
      out << " " << game.vehicle(i).id << "@" << time;
    }
    out << "\n";
  }
  if (order.size() > kEndsInText) out << "  ... and " << order.size() - kEndsInText << " less likely ends\n";
}

std::vector<Profile> EndDistributionReport::claimed_equilibria() const {
  std::vector<Profile> out;
  for (const EndPoint& e : distribution.ends) out.push_back(e.profile);
  return out;
}

SolverEntry random_order_solver() {
  SolverEntry entry;
  entry.name = "random-order";
  entry.description = "exact distribution of where random-order best (or better) response ends";
  entry.profile_is_equilibrium = true;
  entry.options = {{"rule",
                    "best: a random vehicle takes its best response; better: a random improving (vehicle, slot)",
                    OptionSpec::Type::choice,
                    std::string("best"),
                    0,
                    0,
                    {"best", "better"}},
                   {"max-states",
                    "most profiles explored before giving up (size-cap)",
                    OptionSpec::Type::integer,
                    kDefaultMaxStates,
                    1,
                    1e9,
                    {}},
                   {"potential-max",
                    "also the probability of ending at a maximiser of Phi (runs the exact potential maximiser)",
                    OptionSpec::Type::boolean,
                    true,
                    0,
                    0,
                    {}}};
  entry.csv_columns = EndDistributionReport::csv_columns();
  entry.entry = solve_random_order;
  return entry;
}

}  // namespace platoon
