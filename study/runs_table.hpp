#pragma once
/// runs.csv read whole, for the summaries (which are computed from it alone).

#include <string>
#include <vector>

namespace platoon {

struct RunsTable {
  std::vector<std::string> columns;
  std::vector<std::vector<std::string>> rows;  ///< each as many cells as columns (others are dropped)

  /// The cell of `row` under `column`; empty when the study has no such column.
  const std::string& cell(std::size_t row, const char* column) const;
  /// The cell as a number; NaN when empty.
  double number(std::size_t row, const char* column) const;
};

/// `path` (a runs.csv) read whole; no rows when it is missing.
RunsTable read_runs_table(const std::string& path);

}  // namespace platoon
