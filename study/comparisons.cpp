// The comparison cells of runs.csv and the paired tables of summary.md.
#include "study/comparisons.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <sstream>

#include "model/game.hpp"
#include "solvers/enumeration/enumerate.hpp"
#include "solvers/report_format.hpp"
#include "study/intervals.hpp"
#include "study/runs_table.hpp"
#include "study/study.hpp"

namespace platoon {
namespace fs = std::filesystem;

const std::vector<std::string>& comparison_columns() {
  static const std::vector<std::string> columns = {"w_star",        "w_over_wstar",     "wstar_over_w",
                                                   "max_potential", "at_potential_max", "ne_rank",
                                                   "ne_quantile",   "at_best_ne",       "at_worst_ne"};
  return columns;
}

std::shared_ptr<const EquilibriumList> equilibrium_list(const SolverEntry& solver, const Result& result, const Game&) {
  if (solver.fleet_players) return nullptr;  // fleet-level NE are not the vehicles'
  const auto* summary = result.report_as<EquilibriumSummary>();
  if (summary == nullptr || !summary->complete || !summary->listed_all || summary->equilibria.empty()) return nullptr;
  auto list = std::make_shared<EquilibriumList>();
  list->max_potential = -HUGE_VAL;
  for (const Equilibrium& e : summary->equilibria) {
    list->welfares.push_back(e.welfare);
    list->max_potential = std::max(list->max_potential, e.potential);
  }
  std::sort(list->welfares.begin(), list->welfares.end());
  return list;
}

bool proves_social_optimum(const SolverEntry& solver) {
  return solver.maximises == Maximises::welfare || std::find(solver.csv_columns.begin(), solver.csv_columns.end(),
                                                             "social_optimum_proven") != solver.csv_columns.end();
}

namespace {

/// A cell by column name in one row (a missing column reads as empty).
class RowCells {
 public:
  RowCells(const std::vector<std::string>& columns, std::vector<std::string>& cells)
      : columns_(columns), cells_(cells) {}
  const std::string& get(const char* name) const {
    static const std::string none;
    const std::size_t k = at(name);
    return k < cells_.size() ? cells_[k] : none;
  }
  void set(const char* name, std::string value) {
    const std::size_t k = at(name);
    if (k < cells_.size()) cells_[k] = std::move(value);
  }
  double number(const char* name) const {
    const std::string& cell = get(name);
    return cell.empty() ? std::nan("") : std::stod(cell);
  }

 private:
  std::size_t at(const char* name) const {
    return static_cast<std::size_t>(std::find(columns_.begin(), columns_.end(), name) - columns_.begin());
  }
  const std::vector<std::string>& columns_;
  std::vector<std::string>& cells_;
};

std::string flag(bool b) { return b ? "true" : "false"; }

/// Is the row's solver the vehicle game's enumeration (its `welfare` the best NE's, its
/// worst_welfare the worst's)?
bool enumerates_vehicle_equilibria(const SolverEntry& solver) {
  return !solver.fleet_players &&
         std::find(solver.csv_columns.begin(), solver.csv_columns.end(), "worst_welfare") != solver.csv_columns.end();
}

}  // namespace

void fill_comparison_cells(const std::vector<std::string>& columns, const std::vector<const SolverEntry*>& solvers,
                           const std::vector<std::string>& labels, const std::string& reference,
                           const EquilibriumList* list, std::vector<std::vector<std::string>>& rows) {
  std::vector<RowCells> cells;
  cells.reserve(rows.size());
  for (auto& row : rows) cells.emplace_back(columns, row);
  double w_star = std::nan(""), max_potential = std::nan(""), best_ne = std::nan(""), worst_ne = std::nan("");
  const auto raise = [](double& to, double x) { to = std::isnan(to) ? x : std::max(to, x); };
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const SolverEntry& solver = *solvers[k];
    const RowCells& row = cells[k];
    const bool optimal = row.get("status") == "optimal";
    if (reference.empty() || labels[k] == reference) {
      if (solver.maximises == Maximises::welfare && optimal) raise(w_star, row.number("welfare"));
      if (row.get("social_optimum_proven") == "true") raise(w_star, row.number("social_optimum"));
    }
    if (solver.maximises == Maximises::potential && optimal) raise(max_potential, row.number("potential"));
    if (enumerates_vehicle_equilibria(solver) && row.get("equilibrium_count_exact") == "true" &&
        !row.get("worst_welfare").empty()) {
      best_ne = row.number("welfare");
      worst_ne = row.number("worst_welfare");
    }
  }
  if (list != nullptr) raise(max_potential, list->max_potential);

  for (RowCells& row : cells) {
    for (const std::string& c : comparison_columns()) row.set(c.c_str(), "");
    const double w = row.number("welfare");
    const bool equilibrium = row.get("is_equilibrium") == "true";
    if (!std::isnan(w_star)) {
      row.set("w_star", format_number(w_star));
      // SPEC §2's rule for a ratio whose denominator is not positive, both ways round.
      if (w_star > kTolerance) {
        row.set("w_over_wstar", format_number(w / w_star));
      } else if (std::abs(w_star) <= kTolerance) {
        row.set("w_over_wstar", "1");
      }
      if (const std::optional<double> r = welfare_ratio(w_star, w)) row.set("wstar_over_w", format_number(*r));
    }
    if (!std::isnan(max_potential)) {
      row.set("max_potential", format_number(max_potential));
      row.set("at_potential_max", flag(row.number("potential") >= max_potential - kTolerance));
    }
    if (!std::isnan(best_ne)) {
      row.set("at_best_ne", flag(equilibrium && w >= best_ne - kTolerance));
      row.set("at_worst_ne", flag(equilibrium && w <= worst_ne + kTolerance));
    }
    if (list != nullptr && equilibrium) {
      const std::vector<double>& ws = list->welfares;
      const auto below = static_cast<std::size_t>(std::lower_bound(ws.begin(), ws.end(), w - kTolerance) - ws.begin());
      const auto above = static_cast<std::size_t>(ws.end() - std::upper_bound(ws.begin(), ws.end(), w + kTolerance));
      const std::size_t n = ws.size();
      const std::size_t ties = n - below - above;  // this NE among them
      row.set("ne_rank", std::to_string(above + 1));
      // Mid-rank: 1 at the best NE, 0 at the worst, ties sharing their middle.
      const double quantile =
          n <= 1 ? 1.0
                 : (static_cast<double>(below) + (static_cast<double>(ties) - 1) / 2) / static_cast<double>(n - 1);
      row.set("ne_quantile", format_number(std::clamp(quantile, 0.0, 1.0)));
    }
  }
}

std::vector<std::pair<std::string, std::string>> default_comparisons(const std::vector<std::string>& labels,
                                                                     const std::vector<const SolverEntry*>& solvers) {
  std::vector<std::pair<std::string, std::string>> pairs;
  std::string optimum, dynamics;
  for (std::size_t k = 0; k < labels.size(); ++k) {
    if (optimum.empty() && solvers[k]->maximises == Maximises::welfare) optimum = labels[k];
    if (dynamics.empty() && solvers[k]->name == "best-response") dynamics = labels[k];
  }
  for (const std::string& base : {optimum, dynamics}) {
    if (base.empty()) continue;
    for (const std::string& label : labels) {
      if (label == base || label == optimum) continue;
      if (std::find(pairs.begin(), pairs.end(), std::make_pair(label, base)) == pairs.end()) {
        pairs.emplace_back(label, base);
      }
    }
  }
  return pairs;
}

namespace {

/// One instance's rows by label.
struct InstanceRows {
  std::map<std::string, std::size_t> by_label;
};

/// (N, alpha or "" for instance files, group) as it sorts in the tables: by N, then alpha.
struct Place {
  int n;
  double alpha;  ///< -1: instance files; +inf: every alpha pooled
  std::string group;
  bool operator<(const Place& o) const { return std::tie(n, group, alpha) < std::tie(o.n, o.group, o.alpha); }
};

struct PairSample {
  std::vector<double> differences;
  std::vector<double> time_ratios;  ///< seconds(A) / seconds(B), where both are positive
  std::size_t better = 0, equal = 0, worse = 0, same_profile = 0;
  void add(double a, double b, bool same, double seconds_a, double seconds_b) {
    if (seconds_a > 0 && seconds_b > 0) time_ratios.push_back(seconds_a / seconds_b);
    const double d = a - b;
    differences.push_back(d);
    if (d > kTolerance) {
      ++better;
    } else if (d < -kTolerance) {
      ++worse;
    } else {
      ++equal;
    }
    if (same) ++same_profile;
  }
};

/// The median (the mean of the middle two of an even count); NaN for none.
double median(std::vector<double> v) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const std::size_t m = v.size() / 2;
  return v.size() % 2 == 1 ? v[m] : (v[m - 1] + v[m]) / 2;
}

}  // namespace

std::string paired_comparison_tables(const RunsTable& runs,
                                     const std::vector<std::pair<std::string, std::string>>& pairs,
                                     const std::string& directory, bool files) {
  const fs::path dir(directory);
  // Instances keyed by place and name (a draw studied with several owner counts is one
  // instance per count: the group tells them apart).
  std::map<std::pair<Place, std::string>, InstanceRows> instances;
  for (std::size_t r = 0; r < runs.rows.size(); ++r) {
    const std::string& alpha = runs.cell(r, "alpha");
    const Place place{std::stoi(runs.cell(r, "N")), alpha.empty() ? -1.0 : std::stod(alpha), runs.cell(r, "group")};
    instances[{place, runs.cell(r, "instance")}].by_label[runs.cell(r, "solver")] = r;
  }
  std::map<std::tuple<std::size_t, Place>, PairSample> samples;  // pair index, place
  for (const auto& [key, rows] : instances) {
    for (std::size_t p = 0; p < pairs.size(); ++p) {
      const auto a = rows.by_label.find(pairs[p].first), b = rows.by_label.find(pairs[p].second);
      if (a == rows.by_label.end() || b == rows.by_label.end()) continue;
      const double wa = runs.number(a->second, "welfare"), wb = runs.number(b->second, "welfare");
      const bool same = runs.cell(a->second, "departures") == runs.cell(b->second, "departures");
      const double ta = runs.number(a->second, "seconds"), tb = runs.number(b->second, "seconds");
      samples[{p, key.first}].add(wa, wb, same, ta, tb);
      if (!files) {
        Place pooled = key.first;
        pooled.alpha = HUGE_VAL;
        samples[{p, pooled}].add(wa, wb, same, ta, tb);
      }
    }
  }
  if (samples.empty()) return "";
  // A pooled row only where it pools more than one alpha.
  std::map<std::tuple<std::size_t, int, std::string>, int> alphas_per_pool;
  for (const auto& [key, sample] : samples) {
    const Place& place = std::get<1>(key);
    if (!std::isinf(place.alpha)) ++alphas_per_pool[{std::get<0>(key), place.n, place.group}];
  }
  std::ostringstream csv, md;
  csv << "N,alpha,group,a,b,instances,mean_difference,difference_low,difference_high,better,better_low,better_high,"
         "equal,equal_low,equal_high,worse,worse_low,worse_high,same_profile,same_profile_low,same_profile_high,"
         "median_time_ratio\n";
  md << "\n## Paired comparisons\n\nEach pair (A, B) on the instances both solved, limit-stopped rows included: the "
        "mean difference W(A) − W(B) in $ with its paired 95% interval (Student t on the per-instance "
        "differences), the shares of instances where A's W is above B's by more than 1e-9 $ (A better), within "
        "1e-9 $ (equal) or below it (A worse), and the share where both end at the same profile, each with its "
        "95% Wilson interval; and the median over the instances of A's solve time over B's."
     << (files ? "" : " `all` pools every alpha of an N.") << "\n\n| N | " << (files ? "group" : "alpha")
     << " | A | B | instances | mean W(A) − W(B) | A better | equal | A worse | same profile | time A / B |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& [key, s] : samples) {
    const auto& [p, place] = key;
    const bool pooled = std::isinf(place.alpha);
    if (pooled && alphas_per_pool[{p, place.n, place.group}] < 2) continue;
    const std::size_t n = s.differences.size();
    const Interval d = student_t_mean(s.differences);
    const Interval shares[] = {wilson_share(s.better, n), wilson_share(s.equal, n), wilson_share(s.worse, n),
                               wilson_share(s.same_profile, n)};
    std::string alpha = pooled ? "all" : place.alpha < 0 ? "" : format_number(place.alpha);
    // A generated study's groups (numbers of owners, window widths) go with the alpha.
    const std::string shown = files || place.group.empty() ? alpha : alpha + " (" + place.group + ")";
    csv << place.n << "," << alpha << "," << place.group << "," << pairs[p].first << "," << pairs[p].second << "," << n
        << "," << format_number(d.estimate) << "," << format_number(d.low) << "," << format_number(d.high);
    for (const Interval& i : shares) {
      csv << "," << format_number(i.estimate) << "," << format_number(i.low) << "," << format_number(i.high);
    }
    const double ratio = median(s.time_ratios);
    csv << "," << (std::isnan(ratio) ? "" : format_number(ratio)) << "\n";
    md << "| " << place.n << " | " << (files ? place.group : shown) << " | " << pairs[p].first << " | "
       << pairs[p].second << " | " << n << " | " << plus_minus_cell(d, 2);
    for (const Interval& i : shares) md << " | " << bracket_cell(i, 2);
    char time[32] = "–";
    if (!std::isnan(ratio)) std::snprintf(time, sizeof time, "%.3g", ratio);
    md << " | " << time << " |\n";
  }
  write_atomically((dir / "comparisons.csv").string(), csv.str());
  return md.str();
}

}  // namespace platoon
