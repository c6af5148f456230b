#include "solvers/registry.hpp"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <sstream>

#include "model/errors.hpp"
#include "solvers/best_response/best_response.hpp"
#include "solvers/enumeration/enumerate.hpp"
#include "solvers/exact/exact.hpp"
#if PLATOON_HAS_MILP
#include "solvers/milp/milp.hpp"
#endif
#if PLATOON_HAS_MARKOV
#include "solvers/markov/random_order.hpp"
#endif
#if PLATOON_HAS_FLEET
#include "solvers/fleet/fleet.hpp"
#endif
#if PLATOON_HAS_LOGIT
#include "solvers/logit/logit.hpp"
#endif

namespace platoon {
namespace {

std::string type_name(OptionSpec::Type type) {
  switch (type) {
    case OptionSpec::Type::boolean:
      return "bool";
    case OptionSpec::Type::integer:
      return "integer";
    case OptionSpec::Type::real:
      return "number";
    case OptionSpec::Type::choice:
      return "choice";
    case OptionSpec::Type::text:
      return "text";
  }
  return "value";
}

std::string option_names(const SolverEntry& solver) {
  std::string out;
  for (const OptionSpec& o : solver.options) out += (out.empty() ? "" : ", ") + o.name;
  return out.empty() ? "none" : out;
}

std::string join(const std::vector<std::string>& items) {
  std::string out;
  for (const std::string& s : items) out += (out.empty() ? "" : ", ") + s;
  return out;
}

/// Checks one value against its entry; InvalidInput at `path` when it does not fit.
OptionValue checked(const OptionSpec& spec, OptionValue value, const std::string& path) {
  using Type = OptionSpec::Type;
  // A whole number is also a number.
  if (spec.type == Type::real && std::holds_alternative<std::int64_t>(value)) {
    value = static_cast<double>(std::get<std::int64_t>(value));
  }
  const bool fits =
      (spec.type == Type::boolean && std::holds_alternative<bool>(value)) ||
      (spec.type == Type::integer && std::holds_alternative<std::int64_t>(value)) ||
      (spec.type == Type::real && std::holds_alternative<double>(value)) ||
      ((spec.type == Type::choice || spec.type == Type::text) && std::holds_alternative<std::string>(value));
  if (!fits) throw InvalidInput(path, "must be a " + type_name(spec.type) + ", got " + to_string(value));
  if (spec.type == Type::integer || spec.type == Type::real) {
    const double x =
        spec.type == Type::integer ? static_cast<double>(std::get<std::int64_t>(value)) : std::get<double>(value);
    if (!(x >= spec.min && x <= spec.max)) {
      throw InvalidInput(path, to_string(value) + " is outside [" + to_string(OptionValue(spec.min)) + ", " +
                                   to_string(OptionValue(spec.max)) + "]");
    }
  }
  if (spec.type == Type::choice) {
    const std::string& s = std::get<std::string>(value);
    bool known = false;
    for (const std::string& c : spec.choices) known = known || c == s;
    if (!known) throw InvalidInput(path, "unknown value \"" + s + "\" (expected one of: " + join(spec.choices) + ")");
  }
  return value;
}

std::vector<SolverEntry> make_registry() {
  // Engines of the exact maximisers: the dynamic program, then each optional engine.
  std::vector<MaximiserEngine> engines{dynamic_program_engine()};
#if PLATOON_HAS_MILP
  engines.push_back(milp_engine());
#endif
  // Adding a solver family: its folder under solvers/, one CMake call, one line here.
  std::vector<SolverEntry> solvers{best_response_solver(), cooperative_local_solver(), enumerate_solver(),
                                   potential_max_solver(engines), optimum_solver(engines)};
#if PLATOON_HAS_MARKOV
  solvers.push_back(random_order_solver());
#endif
#if PLATOON_HAS_FLEET
  solvers.push_back(fleet_best_response_solver());
  solvers.push_back(fleet_enumerate_solver());
#endif
#if PLATOON_HAS_LOGIT
  solvers.push_back(logit_solver());
#endif
  return solvers;
}

}  // namespace

const OptionSpec* SolverEntry::option(std::string_view key) const {
  for (const OptionSpec& o : options) {
    if (o.name == key) return &o;
  }
  return nullptr;
}

const OptionSpec& SolverEntry::require_option(const std::string& key) const {
  const OptionSpec* spec = option(key);
  if (spec == nullptr) {
    throw InvalidInput(key, "unknown option of solver " + name + " (its options: " + option_names(*this) + ")");
  }
  return *spec;
}

OptionValues SolverEntry::resolve(const OptionValues& given) const {
  OptionValues out;
  for (const auto& [key, value] : given.all()) {
    out.set(key, checked(require_option(key), value, key));
  }
  for (const OptionSpec& o : options) {
    if (!out.has(o.name)) out.set(o.name, o.default_value);
  }
  return out;
}

OptionValue SolverEntry::parse_value(const std::string& key, const std::string& text) const {
  const OptionSpec* spec = &require_option(key);
  switch (spec->type) {
    case OptionSpec::Type::boolean:
      if (text == "true" || text == "1" || text == "on") return true;
      if (text == "false" || text == "0" || text == "off") return false;
      throw InvalidInput(key, "must be true or false, got \"" + text + "\"");
    case OptionSpec::Type::integer: {
      errno = 0;
      char* end = nullptr;
      const long long n = std::strtoll(text.c_str(), &end, 10);
      if (text.empty() || *end != '\0' || errno != 0)
        throw InvalidInput(key, "must be a whole number, got \"" + text + "\"");
      return static_cast<std::int64_t>(n);
    }
    case OptionSpec::Type::real: {
      errno = 0;
      char* end = nullptr;
      const double x = std::strtod(text.c_str(), &end);
      if (text.empty() || *end != '\0' || errno != 0 || !std::isfinite(x)) {
        throw InvalidInput(key, "must be a finite number, got \"" + text + "\"");
      }
      return x;
    }
    case OptionSpec::Type::choice:
    case OptionSpec::Type::text:
      return text;
  }
  return text;
}

Result SolverEntry::solve(const Game& game, const Options& options, const Hooks& hooks) const {
  Options resolved = options;
  resolved.values = resolve(options.values);
  return entry(game, resolved, hooks);
}

const std::vector<SolverEntry>& registered_solvers() {
  static const std::vector<SolverEntry> entries = make_registry();
  return entries;
}

const SolverEntry* find_solver(std::string_view name) {
  for (const SolverEntry& e : registered_solvers()) {
    if (e.name == name) return &e;
  }
  return nullptr;
}

const SolverEntry& require_solver(std::string_view name, const std::string& path) {
  const SolverEntry* s = find_solver(name);
  if (s == nullptr)
    throw InvalidInput(path, "unknown solver \"" + std::string(name) + "\" (known: " + solver_names() + ")");
  return *s;
}

std::string solver_names() {
  std::string out;
  for (const SolverEntry& e : registered_solvers()) out += (out.empty() ? "" : ", ") + e.name;
  return out;
}

std::string describe_options(const SolverEntry& solver) {
  std::ostringstream out;
  if (solver.options.empty()) out << "  (no options of its own)\n";
  for (const OptionSpec& o : solver.options) {
    out << "  --" << o.name << " <" << type_name(o.type) << ">  default "
        << (to_string(o.default_value).empty() ? "(none)" : to_string(o.default_value));
    if (o.type == OptionSpec::Type::integer || o.type == OptionSpec::Type::real) {
      out << ", range [" << to_string(OptionValue(o.min)) << ", " << to_string(OptionValue(o.max)) << "]";
    }
    if (o.type == OptionSpec::Type::choice) out << ", one of: " << join(o.choices);
    out << "\n      " << o.description << "\n";
  }
  return out.str();
}

std::string options_markdown(const SolverEntry& solver) {
  std::ostringstream out;
  if (solver.options.empty()) {
    out << "No options of its own.\n";
    return out.str();
  }
  // A `|` inside a cell would end it.
  const auto cell = [](std::string text) {
    for (std::size_t at = text.find('|'); at != std::string::npos; at = text.find('|', at + 2))
      text.replace(at, 1, "\\|");
    return text;
  };
  out << "| option | type | default | accepted | what it does |\n| --- | --- | --- | --- | --- |\n";
  for (const OptionSpec& o : solver.options) {
    const std::string value = to_string(o.default_value);
    std::string accepted = "any text";
    if (o.type == OptionSpec::Type::boolean) accepted = "true, false";
    if (o.type == OptionSpec::Type::integer || o.type == OptionSpec::Type::real) {
      accepted = "[" + to_string(OptionValue(o.min)) + ", " + to_string(OptionValue(o.max)) + "]";
    }
    if (o.type == OptionSpec::Type::choice) accepted = join(o.choices);
    out << "| `--" << o.name << "` | " << type_name(o.type) << " | " << (value.empty() ? "(none)" : "`" + value + "`")
        << " | " << cell(accepted) << " | " << cell(o.description) << " |\n";
  }
  return out.str();
}

}  // namespace platoon
