#pragma once
/// The MILP engine of the exact maximisers (CBC): the only place that includes COIN-OR
/// headers. Built when the CMake option PLATOON_WITH_CBC is on.

#include "solvers/maximiser.hpp"

namespace platoon {

/// The engine `milp`: maximises W or Phi as a MILP solved by CBC. Variables: x[i][slot]
/// (vehicle i leaves at slot) and y[e][slot][k] (at least k vehicles on edge e at slot),
/// with sum_k y = sum_i x and y[k+1] <= y[k]; the objective puts d(e) (G(k) - G(k-1)) on
/// y[e][slot][k] (G = n f(n) for W, r for Phi) and -beta_i(slot) on x[i][slot], so any
/// saving table is exact. Its option `write-mps` also writes the model to a file (as a
/// minimisation of minus the objective). Honours the watch's time and node limits and
/// cancel flag between CBC's nodes; at a limit the answer is the better of CBC's best
/// solution and best response's outcome.
MaximiserEngine milp_engine();

}  // namespace platoon
