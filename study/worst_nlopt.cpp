// The NLopt engine of the worst-case search (built with PLATOON_WITH_NLOPT).
#include "study/worst_nlopt.hpp"

#include <algorithm>
#include <exception>
#include <map>
#include <nlopt.hpp>
#include <stdexcept>

#include "model/generator.hpp"

namespace platoon {
namespace {

nlopt::algorithm global_algorithm(const std::string& name) {
  static const std::map<std::string, nlopt::algorithm> table{{"DIRECT-L", nlopt::GN_DIRECT_L},
                                                             {"CRS2-LM", nlopt::GN_CRS2_LM},
                                                             {"ISRES", nlopt::GN_ISRES},
                                                             {"MLSL", nlopt::G_MLSL},
                                                             {"ESCH", nlopt::GN_ESCH}};
  const auto it = table.find(name);
  if (it == table.end()) throw std::logic_error("nlopt_maximise: unknown global algorithm " + name);
  return it->second;
}

nlopt::algorithm local_algorithm(const std::string& name) {
  static const std::map<std::string, nlopt::algorithm> table{
      {"Sbplx", nlopt::LN_SBPLX}, {"COBYLA", nlopt::LN_COBYLA}, {"Nelder-Mead", nlopt::LN_NELDERMEAD}};
  const auto it = table.find(name);
  if (it == table.end()) throw std::logic_error("nlopt_maximise: unknown local algorithm " + name);
  return it->second;
}

/// What the C callback needs; NLopt's C++ wrapper turns any exception into a bare
/// "forced stop", so the callback keeps the real one here for the caller.
struct Callback {
  const std::function<double(const std::vector<double>&)>* value;
  const std::function<bool()>* stop;
  std::vector<double> point;
  std::exception_ptr failure;
  bool stopped = false;
  std::int64_t count = 0;  // evaluations made
};

double call(unsigned n, const double* x, double* /*gradient*/, void* data) {
  auto* c = static_cast<Callback*>(data);
  if (c->stopped || (*c->stop)()) {
    c->stopped = true;
    throw nlopt::forced_stop();
  }
  ++c->count;
  try {
    c->point.assign(x, x + n);
    return (*c->value)(c->point);
  } catch (...) {
    c->failure = std::current_exception();
    c->stopped = true;
    throw nlopt::forced_stop();
  }
}

void set_unit_box(nlopt::opt& opt, std::size_t n) {
  opt.set_lower_bounds(std::vector<double>(n, 0.0));
  opt.set_upper_bounds(std::vector<double>(n, 1.0));
}

/// Runs `opt` from x; the end of its budget, a forced stop and NLopt's own failures
/// (roundoff, a degenerate simplex) all simply end the phase: the caller tracks the best.
void run(nlopt::opt& opt, std::vector<double>& x, Callback& callback) {
  double best = 0;
  try {
    opt.optimize(x, best);
  } catch (const nlopt::forced_stop&) {
  } catch (const nlopt::roundoff_limited&) {
  } catch (const std::runtime_error&) {
    // "nlopt failure": the phase is over; what it evaluated is already tracked.
  }
  if (callback.failure) std::rethrow_exception(callback.failure);
}

}  // namespace

void nlopt_maximise(const std::string& algorithm, const std::string& local, std::vector<double> start,
                    std::int64_t budget, double polish_share, std::uint64_t seed,
                    const std::function<double(const std::vector<double>&)>& value, const std::function<bool()>& stop) {
  const std::size_t n = start.size();
  Callback callback{&value, &stop, {}, nullptr, false};
  nlopt::srand(static_cast<unsigned long>(seed));
  std::vector<double> x = std::move(start);
  Rng restarts(seed ^ 0x9e3779b97f4a7c15ULL);
  // A global algorithm may converge before its budget is spent (CRS2's population
  // collapses on a plateau, ISRES's and ESCH's steps shrink): it then restarts from a new
  // random point with what is left, so that every algorithm spends the same
  // budget as random sampling does.
  while (!callback.stopped && callback.count < budget) {
    const std::int64_t before = callback.count;
    const std::int64_t remaining = budget - callback.count;
    const auto polish = static_cast<std::int64_t>(static_cast<double>(remaining) * polish_share);
    if (remaining - polish > 0) {
      nlopt::opt global(global_algorithm(algorithm), static_cast<unsigned>(n));
      set_unit_box(global, n);
      global.set_max_objective(call, &callback);
      global.set_maxeval(static_cast<int>(remaining - polish));
      if (algorithm == "MLSL") {
        // MLSL's local searches are kept short (10 (n + 1) evaluations, or a simplex of 1 %):
        // the losses are piecewise constant, so a long local run only walks a plateau. Its
        // sample points are pseudo-random (G_MLSL, not the Sobol sequence of G_MLSL_LDS), so
        // that its starts differ.
        nlopt::opt inner(local_algorithm(local), static_cast<unsigned>(n));
        inner.set_xtol_rel(1e-2);
        inner.set_maxeval(static_cast<int>(10 * (n + 1)));
        global.set_local_optimizer(inner);
      }
      run(global, x, callback);
    }
    if (!callback.stopped && polish > 0 && callback.count < budget) {
      // The polish starts from the best point the global phase returned (NLopt's x).
      nlopt::opt polisher(local_algorithm(local), static_cast<unsigned>(n));
      set_unit_box(polisher, n);
      polisher.set_max_objective(call, &callback);
      polisher.set_maxeval(static_cast<int>(budget - callback.count));
      polisher.set_initial_step(0.05);
      polisher.set_xtol_rel(1e-6);
      for (double& xi : x) xi = std::min(1.0, std::max(0.0, xi));
      run(polisher, x, callback);
    }
    if (callback.count == before) break;  // NLopt refused to evaluate anything more
    for (double& xi : x) xi = restarts.uniform();
  }
}

}  // namespace platoon
