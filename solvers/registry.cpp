#include "solvers/registry.hpp"

#include "solvers/best_response/best_response.hpp"
#include "solvers/enumeration/enumerate.hpp"
#include "solvers/exact/exact.hpp"

namespace platoon {

std::string to_string(Status status) {
  switch (status) {
    case Status::equilibrium: return "equilibrium";
    case Status::local_optimum: return "local-optimum";
    case Status::optimal: return "optimal";
    case Status::limit_reached: return "limit-reached";
  }
  return "unknown";
}

const std::vector<SolverEntry>& registered_solvers() {
  // Adding a solver: its folder under solvers/ and one line here.
  static const std::vector<SolverEntry> entries = {
      {"best-response", "best-response dynamics, the paper's Algorithm 1 (an NE)", solve_best_response, false},
      {"cooperative-local", "the paper's cooperative solution: sweeps maximising W", solve_cooperative_local, false},
      {"enumerate", "every pure NE, with W*, the price of anarchy and of stability", solve_enumerate, true},
      {"potential-max", "a profile maximising the potential (an NE), proven", solve_potential_max, true},
      {"optimum", "the social optimum W*, proven (--engine dp or milp)", solve_optimum, true},
  };
  return entries;
}

const SolverEntry* find_solver(std::string_view name) {
  for (const SolverEntry& e : registered_solvers()) {
    if (e.name == name) return &e;
  }
  return nullptr;
}

std::string solver_names() {
  std::string out;
  for (const SolverEntry& e : registered_solvers()) out += (out.empty() ? "" : ", ") + e.name;
  return out;
}

}  // namespace platoon
