#pragma once
/// How the dynamics' distributions are written: JSON members (the `random-order` solver's
/// solution and `platoon analyze dynamics`) and the CSVs that the plots read.

#include <nlohmann/json.hpp>
#include <string>

#include "solvers/markov/vehicle_dynamics.hpp"

namespace platoon {

/// The end distribution as JSON members of `out`.
void write_end_distribution(const Game& game, const EndDistribution& d, nlohmann::ordered_json& out);
/// The logit analysis as JSON members of `out`.
void write_logit_dynamics(const Game& game, const LogitDynamics& d, nlohmann::ordered_json& out);

/// end_points.csv: one row per end, most likely first (ties in discovery order).
std::string end_points_csv(const Game& game, const EndDistribution& d);
/// logit.csv: one row per beta.
std::string logit_csv(const LogitDynamics& d);

}  // namespace platoon
