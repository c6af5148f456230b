#pragma once
/// The solution file (SPEC §4, `platoon-solution/1`): writing a Result, reading a profile.

#include <nlohmann/json.hpp>
#include <string>

#include "model/evaluation.hpp"
#include "solvers/solver.hpp"

namespace platoon {

/// Departures, utilities and every figure of `profile`, as the shared part of a solution
/// and of `evaluate`'s report.
nlohmann::ordered_json profile_to_json(const Game& game, const Profile& profile, const Evaluation& evaluation);

/// The whole `platoon-solution/1` object for a solver's result; `with_trace` adds the
/// `trace` member (empty when nothing moved).
nlohmann::ordered_json solution_to_json(const Game& game, const std::string& solver, const Result& result,
                                        bool with_trace = false);

/// `platoon evaluate`'s report (`platoon-evaluation/1`): every figure of `profile`, whether
/// it is an NE and each vehicle's improving moves.
nlohmann::ordered_json evaluation_to_json(const Game& game, const Profile& profile);

/// The profile in a solution's `departures` (every vehicle, each at one of its slots).
/// Throws InvalidInput naming the JSON path otherwise.
Profile parse_solution_profile(const Game& game, const std::string& text);

}  // namespace platoon
