// summary.csv and summary.md, computed from runs.csv alone.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "model/errors.hpp"
#include "model/game.hpp"
#include "solvers/report_format.hpp"
#include "study/comparisons.hpp"
#include "study/intervals.hpp"
#include "study/runs_table.hpp"
#include "study/study.hpp"

namespace platoon {
namespace fs = std::filesystem;
namespace {

// Timing last: readers compare the other columns across runs.
const std::vector<const char*> kFigures = {"welfare",
                                           "fuel_saving",
                                           "deviation_cost",
                                           "potential",
                                           "non_platooning_share",
                                           "equilibrium_count",
                                           "poa",
                                           "pos",
                                           "worst_welfare",
                                           "worst_fuel_saving",
                                           "worst_non_platooning_share",
                                           "expected_welfare",
                                           "p_potential_max",
                                           "seconds"};
// Indices into kFigures of the figures the tables read.
constexpr std::size_t kWelfare = 0, kWorstWelfare = 8, kExpectedWelfare = 11, kPotentialMaxProbability = 12,
                      kSeconds = 13;

using GroupKey = std::tuple<int, double, std::string, std::string>;  // N, alpha (-1 for none), group, solver

/// How many rows of a group say true of a yes-or-no cell, of those where it is known.
struct Share {
  std::size_t yes = 0, known = 0;
  void add(const std::string& cell) {
    if (cell.empty()) return;
    ++known;
    if (cell == "true") ++yes;
  }
  Interval interval() const { return wilson_share(yes, known); }
};

/// The rows of one group and the values of each figure (kFigures order) among them.
struct Group {
  std::size_t rows = 0, limit_rows = 0;
  std::size_t cycle_rows = 0;           ///< dynamics that went round (the fleet game)
  std::size_t no_equilibrium_rows = 0;  ///< complete enumerations that found no NE
  std::vector<std::vector<double>> values;
  // The comparison cells (study/comparisons.hpp), and the bootstrap intervals of their
  // means (computed once: summary.csv and summary.md both show them).
  std::vector<double> w_over_wstar, ne_quantile;
  Interval w_over_wstar_mean{}, ne_quantile_mean{};
  double worst_w_over_wstar = HUGE_VAL, worst_wstar_over_w = -HUGE_VAL;  ///< W*/W: +inf where W <= 0 < W*
  Share at_wstar, equilibrium, at_best_ne, at_worst_ne, at_potential_max;
};

struct Groups {
  std::map<GroupKey, Group> by_key;
  std::vector<GroupKey> order;  // by N, then alpha; solvers in the order of the rows
};

/// runs.csv read into groups. A figure no solver of the study reports has no column: its
/// cells read as empty.
Groups read_groups(const RunsTable& runs) {
  Groups out;
  for (std::size_t r = 0; r < runs.rows.size(); ++r) {
    const auto cell = [&](const char* name) -> const std::string& { return runs.cell(r, name); };
    const std::string& alpha = cell("alpha");
    GroupKey key{std::stoi(cell("N")), alpha.empty() ? -1.0 : std::stod(alpha), cell("group"), cell("solver")};
    auto [it, fresh] = out.by_key.try_emplace(key);
    if (fresh) {
      out.order.push_back(key);
      it->second.values.resize(kFigures.size());
    }
    Group& g = it->second;
    ++g.rows;
    if (cell("status") == "limit-reached") ++g.limit_rows;
    if (cell("status") == "cycle") ++g.cycle_rows;
    if (cell("equilibrium_count") == "0" && cell("equilibrium_count_exact") == "true") ++g.no_equilibrium_rows;
    for (std::size_t f = 0; f < kFigures.size(); ++f) {
      if (!cell(kFigures[f]).empty()) g.values[f].push_back(runs.number(r, kFigures[f]));
    }
    if (!cell("w_star").empty()) {
      const double ratio = runs.number(r, "w_over_wstar");
      if (!std::isnan(ratio)) {
        g.w_over_wstar.push_back(ratio);
        g.worst_w_over_wstar = std::min(g.worst_w_over_wstar, ratio);
      }
      const double inverse = runs.number(r, "wstar_over_w");
      g.worst_wstar_over_w = std::max(g.worst_wstar_over_w, std::isnan(inverse) ? HUGE_VAL : inverse);
      g.at_wstar.add(runs.number(r, "welfare") >= runs.number(r, "w_star") - kTolerance ? "true" : "false");
    }
    g.equilibrium.add(cell("is_equilibrium"));
    g.at_best_ne.add(cell("at_best_ne"));
    g.at_worst_ne.add(cell("at_worst_ne"));
    g.at_potential_max.add(cell("at_potential_max"));
    if (!cell("ne_quantile").empty()) g.ne_quantile.push_back(runs.number(r, "ne_quantile"));
  }
  for (auto& [key, g] : out.by_key) {
    g.w_over_wstar_mean = bootstrap_mean(g.w_over_wstar);
    g.ne_quantile_mean = bootstrap_mean(g.ne_quantile);
  }
  std::stable_sort(out.order.begin(), out.order.end(), [](const GroupKey& a, const GroupKey& b) {
    if (std::get<0>(a) != std::get<0>(b)) return std::get<0>(a) < std::get<0>(b);
    if (std::get<1>(a) != std::get<1>(b)) return std::get<1>(a) < std::get<1>(b);
    return std::get<2>(a) < std::get<2>(b);
  });
  return out;
}

/// Mean and 95% Student-t half-width; NaN for no values.
std::pair<double, double> mean_ci(const std::vector<double>& v) {
  const Interval i = student_t_mean(v);
  return {i.estimate, i.half_width()};
}

/// "12.3 ± 0.4 ms": seconds in the unit that shows their digits.
std::string duration_cell(std::pair<double, double> s) {
  if (std::isnan(s.first)) return "–";
  const double magnitude = std::abs(s.first);
  const char* unit = magnitude < 1e-3 ? "µs" : magnitude < 1 ? "ms" : "s";
  const double scale = magnitude < 1e-3 ? 1e6 : magnitude < 1 ? 1e3 : 1;
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.1f ± %.1f %s", s.first * scale, s.second * scale, unit);
  return buffer;
}

/// "0.42 ± 0.05"; where mean ± half-width would leave the quantity's range [lo, hi] (a
/// share below 0, a price of anarchy below 1), the interval clipped to it: "0.013 [0.000, 0.039]".
std::string figure_cell(std::pair<double, double> s, int digits, double lo = -HUGE_VAL, double hi = HUGE_VAL) {
  if (std::isnan(s.first)) return "–";
  if (s.first - s.second < lo || s.first + s.second > hi) {
    return bracket_cell({s.first, std::max(lo, s.first - s.second), std::min(hi, s.first + s.second)}, digits);
  }
  return fixed_cell(s.first, digits) + " ± " + fixed_cell(s.second, digits);
}

/// What summary.md's columns mean, at its head.
const char* const kSummaryLegend =
    "Per group (N × alpha, or the instance files' group, × solver): `rows` the instances solved, `limit` those "
    "whose solve a limit stopped (time, nodes or memory: their figures are the best found, PoA and PoS only where "
    "exact); fuel saving and welfare in $ per instance (summed over its trucks), non-platooning the share of trucks "
    "that travel alone, PoA and PoS as ratios, time per solve in the unit shown. Each cell is the mean ± the 95% "
    "confidence half-width (Student t); where that interval would leave the quantity's range (a share below 0 or "
    "above 1, PoA or PoS below 1) it is shown clipped, as the mean and [low, high].";

/// The group of `solver` on the same instances as `key` (same N, alpha and group); null
/// when the study did not run it.
const Group* same_instances(const Groups& groups, GroupKey key, const char* solver) {
  std::get<3>(key) = solver;
  const auto it = groups.by_key.find(key);
  return it == groups.by_key.end() ? nullptr : &it->second;
}

/// Random-order play next to Algorithm 1's fixed order, for every group of a solver that
/// reports the end distribution (`random-order`): empty when the study has none.
std::string random_order_table(const Groups& groups, bool files) {
  std::ostringstream md;
  for (const GroupKey& key : groups.order) {
    const Group& g = groups.by_key.at(key);
    if (g.values[kExpectedWelfare].empty()) continue;
    if (md.tellp() == 0) {
      md << "\n## Random-order play against Algorithm 1's fixed order\n\nW of the fixed-order NE (solver "
            "best-response), the exact expected W where random-order play ends, and the probability that it ends "
            "at a potential maximiser.\n\n| N | "
         << (files ? "files" : "alpha")
         << " | solver | rows solved | W fixed order | E[W] random order | P(ends at max Phi) |\n"
            "|---|---|---|---|---|---|---|\n";
    }
    const Group* fixed = same_instances(groups, key, "best-response");
    const std::string fixed_cell =
        fixed == nullptr ? std::string("–") : figure_cell(mean_ci(fixed->values[kWelfare]), 2);
    const std::string alpha = std::get<1>(key) < 0 ? "" : format_number(std::get<1>(key));
    md << "| " << std::get<0>(key) << " | " << (files ? std::get<2>(key) : alpha) << " | " << std::get<3>(key) << " | "
       << g.values[kExpectedWelfare].size() << " | " << fixed_cell << " | "
       << figure_cell(mean_ci(g.values[kExpectedWelfare]), 2) << " | "
       << figure_cell(mean_ci(g.values[kPotentialMaxProbability]), 3) << " |\n";
  }
  return md.str();
}

/// The NE the logit branch selects against the other solution concepts of the same
/// instances: mean W of logit's NE, of Algorithm 1's (best-response), of the potential
/// maximiser (potential-max), and of the best and the worst NE (enumerate). Nothing when
/// the study did not run logit.
std::string logit_table(const Groups& groups, bool files) {
  std::ostringstream md;
  for (const GroupKey& key : groups.order) {
    if (std::get<3>(key) != "logit") continue;
    if (md.tellp() == 0) {
      md << "\n## The logit selection against the other concepts\n\nMean W ($) of the pure NE the principal "
            "logit branch selects, of Algorithm 1's NE, of the potential maximiser and of the best and the worst "
            "NE, on the same instances.\n\n| N | "
         << (files ? "files" : "alpha")
         << " | rows | logit | best-response | potential-max | best NE | worst NE "
            "|\n|---|---|---|---|---|---|---|---|\n";
    }
    const auto figure = [&](const char* solver, std::size_t f) {
      const Group* other = same_instances(groups, key, solver);
      return other == nullptr ? std::string("–") : figure_cell(mean_ci(other->values[f]), 2);
    };
    const std::string alpha = std::get<1>(key) < 0 ? "" : format_number(std::get<1>(key));
    md << "| " << std::get<0>(key) << " | " << (files ? std::get<2>(key) : alpha) << " | " << groups.by_key.at(key).rows
       << " | " << figure("logit", kWelfare) << " | " << figure("best-response", kWelfare) << " | "
       << figure("potential-max", kWelfare) << " | " << figure("enumerate", kWelfare) << " | "
       << figure("enumerate", kWorstWelfare) << " |\n";
  }
  return md.str();
}

/// "fleets-3" -> 3; 0 for a group that is not a number of owners.
int owners_of(const std::string& group) {
  if (group.rfind("fleets-", 0) != 0) return 0;
  return std::atoi(group.c_str() + 7);
}

/// Vehicle-level against fleet-level play per N and number of owners k, pooled over alpha:
/// PoA and PoS (enumerate, fleet-enumerate), the loss of the dynamics' NE against W*
/// (1 - mean W / mean W*; best-response, fleet-best-response, optimum) and their fuel
/// saving; fleet dynamics that cycled and draws without a fleet NE. Into fleets.csv and a
/// table of summary.md; nothing when the study gave no owners.
std::string fleet_table(const Groups& groups, const fs::path& dir) {
  std::map<std::tuple<int, int, std::string>, Group> pooled;  // N, k, solver
  for (const GroupKey& key : groups.order) {
    const int k = owners_of(std::get<2>(key));
    if (k == 0) continue;
    const Group& g = groups.by_key.at(key);
    Group& p = pooled[{std::get<0>(key), k, std::get<3>(key)}];
    p.values.resize(kFigures.size());
    p.rows += g.rows;
    p.limit_rows += g.limit_rows;
    p.cycle_rows += g.cycle_rows;
    p.no_equilibrium_rows += g.no_equilibrium_rows;
    for (std::size_t f = 0; f < kFigures.size(); ++f)
      p.values[f].insert(p.values[f].end(), g.values[f].begin(), g.values[f].end());
  }
  if (pooled.empty()) return "";
  std::set<std::pair<int, int>> points;
  for (const auto& [key, g] : pooled) points.insert({std::get<0>(key), std::get<1>(key)});
  const auto find = [&](int n, int k, const char* solver) -> const Group* {
    const auto it = pooled.find({n, k, solver});
    return it == pooled.end() ? nullptr : &it->second;
  };
  const auto mean = [&](const Group* g, std::size_t figure) {
    return g == nullptr ? std::nan("") : mean_ci(g->values[figure]).first;
  };
  const auto loss = [&](const Group* play, const Group* optimum) {
    const double w = mean(play, kWelfare), best = mean(optimum, kWelfare);
    return best > 0 ? 1 - w / best : std::nan("");
  };
  const auto cell = [](double x) { return std::isnan(x) ? std::string() : format_number(x); };
  const auto md_cell = [](double x, int digits) {
    if (std::isnan(x)) return std::string("–");
    char buffer[32];
    std::snprintf(buffer, sizeof buffer, "%.*f", digits, x);
    return std::string(buffer);
  };
  std::ostringstream csv, md;
  csv << "N,fleets,instances,vehicle_poa,fleet_poa,vehicle_pos,fleet_pos,vehicle_brd_loss,fleet_brd_loss,"
         "vehicle_fuel_saving,fleet_fuel_saving,fleet_cycles,no_fleet_equilibrium\n";
  md << "\n## Fleet owners against single trucks\n\nPer number of owners k (pooled over alpha): the price of "
        "anarchy and of stability of the vehicle game (enumerate) and of the fleet game (fleet-enumerate), the "
        "loss 1 - mean W / mean W* of Algorithm 1's NE (best-response) and of its fleet form "
        "(fleet-best-response), their mean fuel saving ($), how often the fleet dynamics cycled, and how many "
        "draws have no fleet NE at all.\n\n"
        "| N | k | instances | PoA vehicles | PoA fleets | PoS vehicles | PoS fleets | BRD loss vehicles | "
        "BRD loss fleets | fuel vehicles | fuel fleets | fleet BRD cycled | no fleet NE |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& [n, k] : points) {
    const Group* en = find(n, k, "enumerate");
    const Group* fen = find(n, k, "fleet-enumerate");
    const Group* br = find(n, k, "best-response");
    const Group* fbr = find(n, k, "fleet-best-response");
    const Group* opt = find(n, k, "optimum");
    std::size_t instances = 0;
    for (const Group* g : {en, fen, br, fbr, opt}) instances = std::max(instances, g == nullptr ? 0 : g->rows);
    const double row[] = {mean(en, 6),   mean(fen, 6),   mean(en, 7), mean(fen, 7),
                          loss(br, opt), loss(fbr, opt), mean(br, 1), mean(fbr, 1)};
    csv << n << "," << k << "," << instances;
    for (double x : row) csv << "," << cell(x);
    csv << "," << (fbr ? std::to_string(fbr->cycle_rows) : "") << ","
        << (fen ? std::to_string(fen->no_equilibrium_rows) : "") << "\n";
    md << "| " << n << " | " << k << " | " << instances;
    for (int c = 0; c < 4; ++c) md << " | " << md_cell(row[c], 4);
    for (int c = 4; c < 6; ++c) md << " | " << md_cell(row[c], 4);
    for (int c = 6; c < 8; ++c) md << " | " << md_cell(row[c], 2);
    md << " | " << (fbr ? std::to_string(fbr->cycle_rows) : "–") << " | "
       << (fen ? std::to_string(fen->no_equilibrium_rows) : "–") << " |\n";
  }
  write_atomically(dir / "fleets.csv", csv.str());
  return md.str();
}

/// The group's place in a table: its alpha, or its files' group; a generated study's
/// groups (numbers of owners, window widths) go with the solver.
std::pair<std::string, std::string> place_cells(const GroupKey& key, bool files) {
  const std::string alpha = std::get<1>(key) < 0 ? "" : format_number(std::get<1>(key));
  const std::string solver =
      files || std::get<2>(key).empty() ? std::get<3>(key) : std::get<3>(key) + " (" + std::get<2>(key) + ")";
  return {files ? std::get<2>(key) : alpha, solver};
}

/// Each solver's W against the instance's proven W*: nothing when no row has a W*.
std::string optimum_table(const Groups& groups, bool files) {
  std::ostringstream md;
  for (const GroupKey& key : groups.order) {
    const Group& g = groups.by_key.at(key);
    if (g.at_wstar.known == 0) continue;
    if (md.tellp() == 0) {
      md << "\n## Against the social optimum W*\n\nOn the instances whose W* a solver of the study proved "
            "(column `w_star`): the mean of W / W* with its 95% percentile-bootstrap interval (within the sample's "
            "range), "
            "the worst W / W* and the worst W* / W (the solver's own price of anarchy on these instances; ∞ where "
            "its W is not positive), and the share of instances where it reached W* (within 1e-9 $) with its 95% "
            "Wilson interval.\n\n| N | "
         << (files ? "group" : "alpha")
         << " | solver | instances with W* | mean W / W* | worst W / W* | worst W* / W | at W* |\n"
            "|---|---|---|---|---|---|---|---|\n";
    }
    const auto [place, solver] = place_cells(key, files);
    md << "| " << std::get<0>(key) << " | " << place << " | " << solver << " | " << g.at_wstar.known << " | "
       << bracket_cell(g.w_over_wstar_mean, 3) << " | "
       << (g.w_over_wstar.empty() ? "–" : fixed_cell(g.worst_w_over_wstar, 3)) << " | "
       << (std::isinf(g.worst_wstar_over_w) ? "∞" : fixed_cell(g.worst_wstar_over_w, 3)) << " | "
       << bracket_cell(g.at_wstar.interval(), 2) << " |\n";
  }
  return md.str();
}

/// Which NE each solver ends at, where the study's enumeration knows every NE: nothing
/// when no row says (no enumerate, or its counts were not exact).
std::string selection_table(const Groups& groups, bool files) {
  std::ostringstream md;
  for (const GroupKey& key : groups.order) {
    const Group& g = groups.by_key.at(key);
    if (g.at_best_ne.known == 0 || g.values[kWorstWelfare].size() > 0) continue;  // not the enumeration itself
    if (md.tellp() == 0) {
      md << "\n## Which equilibrium each solver ends at\n\nOn the instances whose every NE the study's "
            "enumeration found: the share of rows whose profile is a pure NE, at a best NE and at a worst NE by W "
            "(within 1e-9 $), and at a maximiser of the potential, each with its 95% Wilson interval; and the mean "
            "W-quantile of the NE reached among the instance's NE (1 the best, 0 the worst, ties sharing their "
            "middle rank; on the instances whose NE were all listed and where the row is an NE), with its 95% "
            "percentile-bootstrap interval.\n\n| N | "
         << (files ? "group" : "alpha")
         << " | solver | instances | an NE | at a best NE | at a worst NE | NE quantile (rows) | at max Phi |\n"
            "|---|---|---|---|---|---|---|---|---|\n";
    }
    const auto [place, solver] = place_cells(key, files);
    md << "| " << std::get<0>(key) << " | " << place << " | " << solver << " | " << g.at_best_ne.known << " | "
       << bracket_cell(g.equilibrium.interval(), 2) << " | " << bracket_cell(g.at_best_ne.interval(), 2) << " | "
       << bracket_cell(g.at_worst_ne.interval(), 2) << " | " << bracket_cell(g.ne_quantile_mean, 2) << " ("
       << g.ne_quantile.size() << ") | " << bracket_cell(g.at_potential_max.interval(), 2) << " |\n";
  }
  return md.str();
}

/// summary.csv's cells of the comparison figures: "mean,low,high" of each interval.
void comparison_csv_cells(const Group& g, std::ostream& csv) {
  const auto put = [&](const Interval& i) {
    if (std::isnan(i.estimate)) {
      csv << ",,,";
    } else {
      csv << "," << format_number(i.estimate) << "," << format_number(i.low) << "," << format_number(i.high);
    }
  };
  put(g.w_over_wstar_mean);
  csv << "," << (g.w_over_wstar.empty() ? "" : format_number(g.worst_w_over_wstar)) << ","
      << (g.at_wstar.known == 0 ? "" : format_number(g.worst_wstar_over_w));
  for (const Share* share : {&g.at_wstar, &g.equilibrium, &g.at_best_ne, &g.at_worst_ne, &g.at_potential_max}) {
    put(share->interval());
  }
  put(g.ne_quantile_mean);
}

const char* const kComparisonCsvColumns =
    ",w_over_wstar_mean,w_over_wstar_low,w_over_wstar_high,w_over_wstar_worst,wstar_over_w_worst,at_wstar_share,"
    "at_wstar_low,at_wstar_high,equilibrium_share,equilibrium_low,equilibrium_high,at_best_ne_share,at_best_ne_low,"
    "at_best_ne_high,at_worst_ne_share,at_worst_ne_low,at_worst_ne_high,at_potential_max_share,at_potential_max_low,"
    "at_potential_max_high,ne_quantile_mean,ne_quantile_low,ne_quantile_high";

/// The pairs the study's config names, or the default ones of its solvers; none when
/// `dir` has no readable config.json.
std::vector<std::pair<std::string, std::string>> compared_pairs(const fs::path& dir) {
  const std::string text = file_bytes((dir / "config.json").string());
  if (text.empty()) return {};
  StudyConfig c;
  try {
    c = parse_study_config(text);
  } catch (const InvalidInput&) {
    return {};
  }
  if (!c.compare.empty()) return c.compare;
  std::vector<std::string> labels;
  std::vector<const SolverEntry*> entries;
  for (const StudySolver& s : c.solvers) {
    labels.push_back(s.label);
    entries.push_back(s.solver);
  }
  return default_comparisons(labels, entries);
}

}  // namespace

void write_summaries(const std::string& directory) {
  const fs::path dir(directory);
  const RunsTable runs = read_runs_table((dir / "runs.csv").string());
  const Groups groups = read_groups(runs);
  std::ostringstream csv, md;
  csv << "N,alpha,group,solver,rows,limit_reached";
  // The comparison figures before the timing, which stays last.
  for (std::size_t f = 0; f < kFigures.size(); ++f) {
    if (f == kSeconds) csv << kComparisonCsvColumns;
    csv << "," << kFigures[f] << "_mean," << kFigures[f] << "_ci95";
  }
  csv << "\n";
  const bool files = !groups.order.empty() && std::get<1>(groups.order.front()) < 0;
  md << "| N | " << (files ? "group" : "alpha")
     << " | solver | rows | limit | fuel saving | non-platooning | welfare | PoA | PoS | time per solve |\n"
     << "|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const GroupKey& key : groups.order) {
    const Group& g = groups.by_key.at(key);
    const std::string alpha = std::get<1>(key) < 0 ? "" : format_number(std::get<1>(key));
    csv << std::get<0>(key) << "," << alpha << "," << std::get<2>(key) << "," << std::get<3>(key) << "," << g.rows
        << "," << g.limit_rows;
    std::vector<std::pair<double, double>> stats;
    for (const auto& v : g.values) {
      if (stats.size() == kSeconds) comparison_csv_cells(g, csv);
      stats.push_back(mean_ci(v));
      if (v.empty()) {
        csv << ",,";
      } else {
        csv << "," << format_number(stats.back().first) << "," << format_number(stats.back().second);
      }
    }
    csv << "\n";
    const auto [place, solver] = place_cells(key, files);
    md << "| " << std::get<0>(key) << " | " << place << " | " << solver << " | " << g.rows << " | " << g.limit_rows
       << " | " << figure_cell(stats[1], 2) << " | " << figure_cell(stats[4], 3, 0, 1) << " | "
       << figure_cell(stats[0], 2) << " | " << figure_cell(stats[6], 3, 1) << " | " << figure_cell(stats[7], 3, 1)
       << " | " << duration_cell(stats[kSeconds]) << " |\n";
  }
  write_atomically(dir / "summary.csv", csv.str());
  write_atomically(dir / "summary.md",
                   std::string("# Study summary\n\n") + kSummaryLegend +
                       (files ? " Rows are named by their instance files; `group` pools them by each instance's own "
                                "`name` without a trailing seed (`-s7` or `-7`), so the files of one set-up drawn "
                                "with different seeds are summarised together."
                              : "") +
                       "\n\n" + md.str() + optimum_table(groups, files) + selection_table(groups, files) +
                       paired_comparison_tables(runs, compared_pairs(dir), dir.string(), files) +
                       random_order_table(groups, files) + logit_table(groups, files) + fleet_table(groups, dir));
}

}  // namespace platoon
