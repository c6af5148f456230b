#pragma once
/// Sequential best-response dynamics (the paper's Algorithm 1) and its cooperative twin.

#include "solvers/solver.hpp"

namespace platoon {

/// Algorithm 1 with the sweep order and tie rule of SPEC §2: from s = t, sweep vehicles in
/// file order, each taking its best response to the current profile, until a sweep
/// changes nothing. Status `equilibrium`; `limit_reached` if stopped by a limit
/// (Limits::nodes counts sweeps here).
Result solve_best_response(const Game& game, const Options& options, const Hooks& hooks = {});

/// The paper's cooperative solution: the same sweeps, each vehicle maximising W with the
/// others fixed. Status `local_optimum`.
Result solve_cooperative_local(const Game& game, const Options& options, const Hooks& hooks = {});

}  // namespace platoon
