#include "study/intervals.hpp"

#include <algorithm>
#include <boost/math/distributions/students_t.hpp>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>

namespace platoon {
namespace {

double mean_of(const std::vector<double>& v) {
  double sum = 0;
  for (double x : v) sum += x;
  return sum / static_cast<double>(v.size());
}

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// splitmix64 (Steele, Lea, Flood 2014): small, exactly specified, so the bootstrap can be
/// redone by anyone from runs.csv.
std::uint64_t splitmix64(std::uint64_t& state) {
  std::uint64_t z = (state += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

}  // namespace

double student_t95(std::size_t df) {
  if (df == 0) return 0;
  const boost::math::students_t dist(static_cast<double>(df));
  return boost::math::quantile(dist, 0.975);
}

Interval student_t_mean(const std::vector<double>& v) {
  if (v.empty()) return {kNaN, kNaN, kNaN};
  const double mean = mean_of(v);
  double var = 0;
  for (double x : v) var += (x - mean) * (x - mean);
  const double sd = v.size() > 1 ? std::sqrt(var / static_cast<double>(v.size() - 1)) : 0;
  const double half = student_t95(v.size() - 1) * sd / std::sqrt(static_cast<double>(v.size()));
  return {mean, mean - half, mean + half};
}

Interval wilson_share(std::size_t k, std::size_t n) {
  if (n == 0) return {kNaN, kNaN, kNaN};
  const double z = 1.959963984540054;
  const double nn = static_cast<double>(n), p = static_cast<double>(k) / nn;
  const double denominator = 1 + z * z / nn;
  const double centre = (p + z * z / (2 * nn)) / denominator;
  const double half = z * std::sqrt(p * (1 - p) / nn + z * z / (4 * nn * nn)) / denominator;
  // Exactly 0 and 1 at the ends, where rounding would leave them a hair inside.
  return {p, k == 0 ? 0.0 : std::max(0.0, centre - half), k == n ? 1.0 : std::min(1.0, centre + half)};
}

Interval bootstrap_mean(const std::vector<double>& v) {
  if (v.empty()) return {kNaN, kNaN, kNaN};
  const double mean = mean_of(v);
  // Every resample of a constant sample is that constant (W / W* of the optimum itself).
  if (std::all_of(v.begin(), v.end(), [&](double x) { return x == v.front(); })) return {mean, mean, mean};
  std::uint64_t state = kBootstrapSeed;
  const std::uint64_t n = v.size();
  std::vector<double> means(kBootstrapResamples);
  for (double& m : means) {
    double sum = 0;
    for (std::uint64_t k = 0; k < n; ++k) sum += v[static_cast<std::size_t>(splitmix64(state) % n)];
    m = sum / static_cast<double>(n);
  }
  std::sort(means.begin(), means.end());
  const auto low = static_cast<std::size_t>(std::floor(0.025 * kBootstrapResamples));
  const auto high = static_cast<std::size_t>(std::ceil(0.975 * kBootstrapResamples)) - 1;
  return {mean, means[low], means[high]};
}

std::string fixed_cell(double x, int digits) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*f", digits, x);
  // A value that rounds to zero is printed without a sign: "-0.00" reads as a difference.
  if (buffer[0] == '-' && std::strspn(buffer + 1, "0.") == std::strlen(buffer + 1)) return buffer + 1;
  return buffer;
}

std::string bracket_cell(const Interval& i, int digits) {
  if (std::isnan(i.estimate)) return "–";
  return fixed_cell(i.estimate, digits) + " [" + fixed_cell(i.low, digits) + ", " + fixed_cell(i.high, digits) + "]";
}

std::string plus_minus_cell(const Interval& i, int digits) {
  if (std::isnan(i.estimate)) return "–";
  return fixed_cell(i.estimate, digits) + " ± " + fixed_cell(i.half_width(), digits);
}

}  // namespace platoon
