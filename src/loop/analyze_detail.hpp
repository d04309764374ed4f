#pragma once
// Small helpers shared by the analyze passes (private to src/loop).
#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include "common/stats.hpp"

namespace turbojav::detail {

/// Robust standard deviation: 1.4826 x the median absolute deviation (stats.hpp's median).
inline double robust_std(const std::vector<double>& v) {
  const double m = median(v);
  std::vector<double> d;
  for (double x : v) d.push_back(std::fabs(x - m));
  return kMadToSigma * median(d);
}

inline std::string join_names(const std::vector<std::string>& v, const std::string& sep) {
  std::string s;
  for (auto& x : v) s += (s.empty() ? "" : sep) + x;
  return s;
}

inline std::string fmt_g(double v, int prec = 3) {
  std::ostringstream os;
  os.precision(prec);
  os << v;
  return os.str();
}

/// A value with its one-sigma uncertainty, to two significant digits of the sigma:
/// 0.89957 +- 0.0047 -> "0.8996 +- 0.0047".
inline std::string fmt_pm(double v, double sd) {
  int dec = 4;
  if (std::isfinite(sd) && sd > 0)
    dec = std::max(0, std::min(12, 1 - static_cast<int>(std::floor(std::log10(sd)))));
  std::ostringstream os;
  os.setf(std::ios::fixed);
  os.precision(dec);
  os << v << " +- " << sd;
  return os.str();
}

}  // namespace turbojav::detail
