#pragma once
/// Random instances: the paper's set-up and random trees, reproducible from a seed on
/// any platform (std::mt19937_64 is fixed by the standard; the mapping to numbers is ours).

#include <cstdint>
#include <random>
#include <string>

#include "model/instance.hpp"

namespace platoon {

/// A portable random source: mt19937_64 with our own mappings, never the standard
/// library's distributions (which differ between implementations).
class Rng {
 public:
  explicit Rng(std::uint64_t seed);
  /// Uniform on [0, 1) with 53 random bits.
  double uniform();
  /// Uniform on [lo, hi).
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  /// Uniform integer on [0, n), unbiased (rejection).
  std::uint64_t below(std::uint64_t n);

 private:
  std::uint64_t next() { return engine_(); }
  std::mt19937_64 engine_;
};

struct GeneratorOptions {
  std::string network = "paper";  ///< "paper" or "random"
  int nodes = 13;                 ///< random trees: nodes including the origin (>= 2)
  int vehicles = 10;
  double alpha = 1500;  ///< t_i ~ U(0, alpha)
  double window = 500;  ///< window [t_i - window, t_i + window]
  std::uint64_t seed = 1;
  double kp = 5e-5;
  double kt = 1.5e-2;
  double min_length = 5000;  ///< random trees: edge lengths U(min, max) metres
  double max_length = 50000;
  /// Fleet owners "F1".."Fk" for the drawn trucks (0: none, every truck its own player),
  /// given by assign_fleets with `fleet_split` and `fleet_shares`, as a study's `fleets`.
  int fleets = 0;
  std::string fleet_split = "uniform";  ///< "uniform", "destination" or "shares"
  std::vector<double> fleet_shares;     ///< "shares": owner j's weight
};

/// The paper's road network (its figure of the network used for numerical results).
std::vector<RoadSegment> paper_road_segments();

/// A random instance: destinations uniform on the non-origin nodes, preferred times
/// U(0, alpha), windows of +-window. Random trees attach node k to a uniform earlier node.
/// With options.fleets > 0 the trucks are then given to owners (assign_fleets).
Instance generate_instance(const GeneratorOptions& options);

/// Gives the trucks of a generated draw to k owners "F1".."Fk": "uniform" (each truck to
/// an owner at random), "destination" (each destination node to an owner at random, its
/// trucks with it) or "shares" (truck to owner j with probability shares[j] / their sum).
/// Its own random stream (the draw's seed and k), so the trucks are those of the draw
/// without owners whatever k; the name gains "-fk". InvalidInput at `fleets`/`fleet-split`.
void assign_fleets(Instance& instance, int k, const std::string& split, const std::vector<double>& shares,
                   std::uint64_t seed);

}  // namespace platoon
