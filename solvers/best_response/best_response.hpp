#pragma once
/// Sequential best-response dynamics (the paper's Algorithm 1) and its cooperative twin.

#include "solvers/registry.hpp"

namespace platoon {

/// `best-response`: Algorithm 1 with the sweep order and tie rule of SPEC §2: from s = t,
/// sweep vehicles in file order, each taking its best response to the current profile,
/// until a sweep changes nothing. Status `equilibrium`; `limit_reached` if stopped by a
/// limit (Limits::nodes counts sweeps here). Option `incremental` (default true): false
/// uses the from-scratch reference best response.
SolverEntry best_response_solver();

/// `cooperative-local`: the paper's cooperative solution: the same sweeps, each vehicle
/// maximising W with the others fixed. Status `local_optimum`.
SolverEntry cooperative_local_solver();

/// The same sweeps run inside another solver, under that solver's watch (its limits and
/// cancel flag hold; each sweep counts one node). `objective` utility is Algorithm 1,
/// welfare the cooperative search. They start from `start` when given (s = t otherwise).
Result sweep_dynamics(const Game& game, Objective objective, StopWatch& watch, const Profile* start = nullptr);

}  // namespace platoon
