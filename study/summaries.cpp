// summary.csv and summary.md, computed from runs.csv alone.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "solvers/report_format.hpp"
#include "study/study.hpp"

namespace platoon {
namespace fs = std::filesystem;
namespace {

/// Splits a runs.csv line (no field holds a comma).
std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  std::istringstream in(line);
  while (std::getline(in, cell, ',')) out.push_back(cell);
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

/// Two-sided 95% Student t quantile for `df` degrees of freedom.
double t95(std::size_t df) {
  static const double table[] = {0,     12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228,
                                 2.201, 2.179,  2.160, 2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080,
                                 2.074, 2.069,  2.064, 2.060, 2.056, 2.052, 2.048, 2.045, 2.042};
  if (df == 0) return 0;
  if (df <= 30) return table[df];
  if (df <= 60) return 2.000;
  if (df <= 120) return 1.980;
  return 1.960;
}

}  // namespace

void write_summaries(const std::string& directory) {
  const fs::path dir(directory);
  std::ifstream in(dir / "runs.csv");
  std::string line;
  std::getline(in, line);
  const std::vector<std::string> columns = split(line);
  // A figure no solver of the study reports has no column: its cells read as empty.
  const std::string none;
  auto column = [&](const char* name) {
    return static_cast<std::size_t>(std::find(columns.begin(), columns.end(), name) - columns.begin());
  };
  auto cell_of = [&](const std::vector<std::string>& cells, const char* name) -> const std::string& {
    const std::size_t k = column(name);
    return k < cells.size() ? cells[k] : none;
  };
  const std::vector<const char*> figures = {"welfare",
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
                                            "seconds"};
  struct Group {
    std::size_t rows = 0, limit_rows = 0;
    std::vector<std::vector<double>> values;
  };
  std::map<std::tuple<int, double, std::string>, Group> groups;  // keyed by N, alpha, solver
  std::vector<std::tuple<int, double, std::string>> order;
  while (std::getline(in, line)) {
    const auto cells = split(line);
    if (cells.size() != columns.size()) continue;
    const double alpha = cell_of(cells, "alpha").empty() ? std::nan("") : std::stod(cell_of(cells, "alpha"));
    auto key =
        std::make_tuple(std::stoi(cells[column("N")]), std::isnan(alpha) ? -1.0 : alpha, cells[column("solver")]);
    auto [it, fresh] = groups.try_emplace(key);
    if (fresh) {
      order.push_back(key);
      it->second.values.resize(figures.size());
    }
    Group& g = it->second;
    ++g.rows;
    if (cells[column("status")] == "limit-reached") ++g.limit_rows;
    for (std::size_t f = 0; f < figures.size(); ++f) {
      const std::string& cell = cell_of(cells, figures[f]);
      if (!cell.empty()) g.values[f].push_back(std::stod(cell));
    }
  }
  // Stable: within one N and alpha, solvers keep the order of the rows (the config's).
  std::stable_sort(order.begin(), order.end(), [](const auto& a, const auto& b) {
    if (std::get<0>(a) != std::get<0>(b)) return std::get<0>(a) < std::get<0>(b);
    return std::get<1>(a) < std::get<1>(b);
  });
  std::ostringstream csv, md;
  csv << "N,alpha,solver,rows,limit_reached";
  for (const char* f : figures) csv << "," << f << "_mean," << f << "_ci95";
  csv << "\n";
  md << "| N | alpha | solver | rows | limit | fuel saving | non-platooning | welfare | PoA | PoS | seconds |\n"
     << "|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& key : order) {
    const Group& g = groups.at(key);
    const std::string alpha = std::get<1>(key) < 0 ? "" : format_number(std::get<1>(key));
    csv << std::get<0>(key) << "," << alpha << "," << std::get<2>(key) << "," << g.rows << "," << g.limit_rows;
    std::vector<std::pair<double, double>> stats;
    for (const auto& v : g.values) {
      if (v.empty()) {
        csv << ",,";
        stats.emplace_back(std::nan(""), std::nan(""));
        continue;
      }
      double mean = 0;
      for (double x : v) mean += x;
      mean /= static_cast<double>(v.size());
      double var = 0;
      for (double x : v) var += (x - mean) * (x - mean);
      const double sd = v.size() > 1 ? std::sqrt(var / static_cast<double>(v.size() - 1)) : 0;
      const double ci = t95(v.size() - 1) * sd / std::sqrt(static_cast<double>(v.size()));
      csv << "," << format_number(mean) << "," << format_number(ci);
      stats.emplace_back(mean, ci);
    }
    csv << "\n";
    auto cell = [&](std::size_t f, int digits) {
      if (std::isnan(stats[f].first)) return std::string("–");
      char buffer[64];
      std::snprintf(buffer, sizeof buffer, "%.*f ± %.*f", digits, stats[f].first, digits, stats[f].second);
      return std::string(buffer);
    };
    md << "| " << std::get<0>(key) << " | " << alpha << " | " << std::get<2>(key) << " | " << g.rows << " | "
       << g.limit_rows << " | " << cell(1, 2) << " | " << cell(4, 3) << " | " << cell(0, 2) << " | " << cell(6, 3)
       << " | " << cell(7, 3) << " | " << cell(11, 5) << " |\n";
  }
  write_atomically(dir / "summary.csv", csv.str());
  write_atomically(dir / "summary.md",
                   "# Study summary\n\nMean ± 95% confidence half-width (Student t) per group.\n\n" + md.str());
}

}  // namespace platoon
