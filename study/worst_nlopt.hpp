#pragma once
/// The NLopt engine of the worst-case search: only study/worst_nlopt.cpp sees NLopt's
/// header, and only builds with PLATOON_WITH_NLOPT compile it.

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace platoon {

/// Maximises `value` over the unit cube with the global algorithm `algorithm` (an NLopt
/// name of the search config: DIRECT-L, CRS2-LM, ISRES, MLSL, ESCH), MLSL's local steps and
/// the final polish of the best point by `local` (Sbplx, COBYLA, Nelder-Mead). The polish
/// gets `polish_share` of `budget`; an algorithm that converges early restarts from a
/// random point until the budget is spent. `stop` is asked before each evaluation; when it says
/// so, the run ends there. NLopt's random stream is seeded with `seed` in this thread
/// (its state is thread-local), so a run is reproducible whatever the other threads do.
/// An exception thrown by `value` reaches the caller.
void nlopt_maximise(const std::string& algorithm, const std::string& local, std::vector<double> start,
                    std::int64_t budget, double polish_share, std::uint64_t seed,
                    const std::function<double(const std::vector<double>&)>& value, const std::function<bool()>& stop);

}  // namespace platoon
