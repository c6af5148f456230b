#pragma once
/// The MILP engine of the exact solvers: the only place that includes COIN-OR headers.

#include <string>

#include "solvers/exact/exact.hpp"

namespace platoon {

/// Maximises W or Phi as a MILP solved by CBC. Variables: x[i][slot] (vehicle i leaves
/// at slot) and y[e][slot][k] (at least k vehicles on edge e at slot), with
/// sum_k y = sum_i x and y[k+1] <= y[k]; the objective puts d(e) (G(k) - G(k-1)) on
/// y[e][slot][k] (G = n f(n) for W, r for Phi) and -beta_i(slot) on x[i][slot], so any
/// saving table is exact. When options.write_mps is set the model is also written there
/// (as a minimisation of minus the objective). Honours time and node limits.
Maximum maximise_milp(const Game& game, ExactObjective objective, const Options& options, const StopWatch& watch);

}  // namespace platoon
