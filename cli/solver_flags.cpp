#include "cli/solver_flags.hpp"

#include <algorithm>

#include "model/errors.hpp"

namespace platoon::cli {

void SolverFlags::add_to(CLI::App& command) {
  // One flag per name: solvers that share an option name share its flag, and each solver
  // checks the value against its own table after parsing. Where they describe it
  // differently (arithmetic: a move's gain for the dynamics, the objective's comparisons
  // for the maximisers) the help gives each description with the solvers it belongs to.
  std::map<std::string, std::vector<std::pair<std::string, std::string>>> described;  // text, solvers
  for (const SolverEntry& solver : registered_solvers()) {
    for (const OptionSpec& o : solver.options) {
      auto& texts = described[o.name];
      auto same = std::find_if(texts.begin(), texts.end(), [&](const auto& t) { return t.first == o.description; });
      if (same == texts.end()) {
        texts.emplace_back(o.description, solver.name);
      } else {
        same->second += ", " + solver.name;
      }
    }
  }
  for (const auto& [name, texts] : described) {
    std::string help;
    for (const auto& [text, solvers] : texts) {
      if (!help.empty()) help += "; ";
      help += text;
      help += " (" + solvers + ")";
    }
    flags_[name] = command.add_option("--" + name, text_[name], help);
  }
  command.add_option("--option", pairs_, "a solver option as NAME=VALUE (repeatable; see `platoon solvers`)");
}

OptionValues SolverFlags::values_for(const SolverEntry& solver) const {
  OptionValues values;
  auto take = [&](const std::string& flag, const std::string& name, const std::string& text) {
    try {
      values.set(name, solver.parse_value(name, text));
    } catch (const InvalidInput& e) {
      throw InvalidInput(flag, e.reason());
    }
  };
  for (const auto& [name, flag] : flags_) {
    if (flag->count() > 0) take("--" + name, name, text_.at(name));
  }
  for (const std::string& pair : pairs_) {
    const auto eq = pair.find('=');
    if (eq == std::string::npos || eq == 0) throw InvalidInput("--option", "expected NAME=VALUE, got \"" + pair + "\"");
    take("--option " + pair.substr(0, eq), pair.substr(0, eq), pair.substr(eq + 1));
  }
  try {
    return solver.resolve(values);
  } catch (const InvalidInput& e) {
    throw InvalidInput("--" + e.path(), e.reason());
  }
}

}  // namespace platoon::cli
