#pragma once
// Where a remaining residual lives, when a few throws carry most of it (shared by the words and
// the discrepancy pass, which refits its correction without them).
#include <cstddef>
#include <vector>

#include "common/stats.hpp"
#include "turbojav/residuals.hpp"

namespace turbojav::detail {

/// Throws whose mean squared normalised residual (x, y, phi per frame, at the pooled noise)
/// exceeds kOutlierFactor times the median throw's, when together they carry more than
/// kConcentratedShare of the total. Empty when the residual is spread over the campaign.
struct ResidualConcentration {
  static constexpr double kOutlierFactor = 4.0, kConcentratedShare = 0.5;
  std::vector<size_t> throws;  ///< indices into the errors, ascending
  double share = 0.0;          ///< their part of the total mean square
};

inline ResidualConcentration concentrated_throws(const std::vector<ThrowErrors>& t,
                                                 const TrackNoise& noise) {
  ResidualConcentration r;
  if (t.size() < 5 || !(noise.pos_m > 0) || !(noise.phi_rad > 0)) return r;
  std::vector<double> q;
  for (auto& e : t) {
    const double p = e.rmse_pos_m / noise.pos_m, f = e.rmse_phi_rad / noise.phi_rad;
    q.push_back((p * p + f * f) / 3.0);  // dx^2 + dy^2 in rmse_pos: two of three components
  }
  const double med = median(q);
  double total = 0.0, out = 0.0;
  for (size_t i = 0; i < q.size(); ++i) {
    total += q[i];
    if (q[i] > ResidualConcentration::kOutlierFactor * med) {
      out += q[i];
      r.throws.push_back(i);
    }
  }
  if (r.throws.empty() || !(total > 0) || out < ResidualConcentration::kConcentratedShare * total)
    return {};
  r.share = out / total;
  return r;
}

}  // namespace turbojav::detail
