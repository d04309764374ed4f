#pragma once
// The small statistics every stage needs, written once (private to turbojav_sim, its tests and
// benchmarks): median, mean, sample standard deviation, the robust sd of a set of residuals.
#include <algorithm>
#include <cmath>
#include <vector>

namespace turbojav::detail {

/// Median: the middle value, or the mean of the two middle values for an even count; 0 for an
/// empty set (callers for which an empty set is an error check before).
inline double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const size_t n = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(n), v.end());
  double m = v[n];
  if (v.size() % 2 == 0)
    m = 0.5 * (m + *std::max_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(n)));
  return m;
}

/// Arithmetic mean (NaN for an empty set).
inline double mean(const std::vector<double>& v) {
  double s = 0.0;
  for (double x : v) s += x;
  return s / static_cast<double>(v.size());
}

/// Sample standard deviation (n - 1); 0 for fewer than two values.
inline double sample_std(const std::vector<double>& v) {
  if (v.size() < 2) return 0.0;
  const double m = mean(v);
  double s = 0.0;
  for (double x : v) s += (x - m) * (x - m);
  return std::sqrt(s / static_cast<double>(v.size() - 1));
}

/// 1.4826: the median absolute deviation of a normal sample times this estimates its sd.
constexpr double kMadToSigma = 1.4826;

}  // namespace turbojav::detail
