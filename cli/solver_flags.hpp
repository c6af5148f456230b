#pragma once
/// The per-solver flags of `platoon solve`, built from the registered solvers' option
/// tables: one `--NAME VALUE` flag per option name, and `--option NAME=VALUE`.

#include <CLI/CLI.hpp>
#include <map>
#include <string>
#include <vector>

#include "solvers/registry.hpp"

namespace platoon::cli {

class SolverFlags {
 public:
  /// Adds every registered option name as a flag of `command`, and `--option`.
  void add_to(CLI::App& command);
  /// The values given on the command line, checked against `solver`'s table:
  /// InvalidInput naming the flag when it is not the solver's, or has a bad value.
  OptionValues values_for(const SolverEntry& solver) const;

 private:
  std::map<std::string, std::string> text_;  // per option name, as given
  std::map<std::string, CLI::Option*> flags_;
  std::vector<std::string> pairs_;  // --option NAME=VALUE
};

}  // namespace platoon::cli
