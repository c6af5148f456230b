#pragma once
/// What a study says about its solvers against each other on the same instances: the cells
/// each row gets from the other rows of its instance (W against W*, which NE a solver
/// ended at), and the paired comparisons of summary.md. docs/guide/studies.md defines them.

#include <memory>
#include <string>
#include <vector>

#include "solvers/registry.hpp"

namespace platoon {

/// The columns of runs.csv derived from the rows of the same instance, after the solvers'
/// own and before the timing columns.
const std::vector<std::string>& comparison_columns();

/// An instance's pure NE, when the study's enumeration listed every one: their W and Phi.
/// The rank of a row's NE comes from these (they are not in runs.csv).
struct EquilibriumList {
  std::vector<double> welfares;  ///< ascending
  double max_potential = 0;
};

/// The list behind a result of the vehicle game's enumeration (enumerate), or null when the
/// solver is another one, or its search stopped, or it listed only some of the NE.
std::shared_ptr<const EquilibriumList> equilibrium_list(const SolverEntry& solver, const Result& result,
                                                        const Game& game);

/// The rows of one instance of a study, cell by cell (row k: solver k of `solvers`, under
/// the header `columns`), given their comparison cells: W* from the rows that prove it (only
/// the `reference` label's, when not empty), max Phi, and the rank of each row's NE among
/// the instance's (`list`, when known).
void fill_comparison_cells(const std::vector<std::string>& columns, const std::vector<const SolverEntry*>& solvers,
                           const std::vector<std::string>& labels, const std::string& reference,
                           const EquilibriumList* list, std::vector<std::vector<std::string>>& rows);

/// Whether a row's own solver proves W* for the comparisons: its entry maximises welfare
/// (status optimal), or it reports social_optimum_proven (enumerate).
bool proves_social_optimum(const SolverEntry& solver);

/// Pairs of labels compared in summary.md when a config names none: every solver against
/// the first that proves W* and against best-response, where the study ran them.
std::vector<std::pair<std::string, std::string>> default_comparisons(const std::vector<std::string>& labels,
                                                                     const std::vector<const SolverEntry*>& solvers);

struct RunsTable;

/// summary.md's table of the paired comparisons of `pairs` (labels) in a study's `runs`,
/// and comparisons.csv in its directory `dir`; empty when no pair has rows.
std::string paired_comparison_tables(const RunsTable& runs,
                                     const std::vector<std::pair<std::string, std::string>>& pairs,
                                     const std::string& dir, bool files);

}  // namespace platoon
