#pragma once
/// The 95% intervals of a study's summaries, each fitted to its quantity (docs/guide/studies.md
/// says which is used where): Student t for means of unbounded figures and of paired
/// differences, Wilson for shares, a percentile bootstrap for means of bounded ratios.
/// Every one is a pure function of its sample, so a summary is reproducible from runs.csv.

#include <cstddef>
#include <string>
#include <vector>

namespace platoon {

/// An estimate and its 95% interval [low, high]; all NaN for an empty sample.
struct Interval {
  double estimate;
  double low;
  double high;
  double half_width() const { return (high - low) / 2; }
};

/// Two-sided 95% Student t quantile for `df` degrees of freedom (0 for df = 0).
double student_t95(std::size_t df);

/// The mean and mean ± t95(n - 1) s / sqrt(n) (s the sample standard deviation; one value:
/// a zero-width interval).
Interval student_t_mean(const std::vector<double>& sample);

/// The share k / n and its Wilson score interval (z = 1.959964), which stays in [0, 1] and
/// is not degenerate at 0 or n.
Interval wilson_share(std::size_t k, std::size_t n);

/// Resamples of the percentile bootstrap, and the seed of its generator.
inline constexpr int kBootstrapResamples = 2000;
inline constexpr unsigned long long kBootstrapSeed = 1;

/// The mean and its 95% percentile bootstrap interval: kBootstrapResamples resamples of n
/// indices drawn as splitmix64(kBootstrapSeed) mod n, their means sorted ascending, low the
/// one at floor(0.025 B), high the one at ceil(0.975 B) - 1. Within the sample's range, so a
/// ratio in [0, 1] keeps its interval there.
Interval bootstrap_mean(const std::vector<double>& sample);

/// `x` with `digits` decimals; a value that rounds to zero without its sign.
std::string fixed_cell(double x, int digits);
/// "0.42 [0.31, 0.55]" with `digits` decimals; "–" for an empty sample.
std::string bracket_cell(const Interval& interval, int digits);
/// "0.42 ± 0.05" (a symmetric interval); "–" for an empty sample.
std::string plus_minus_cell(const Interval& interval, int digits);

}  // namespace platoon
