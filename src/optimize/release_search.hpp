#pragma once
// The local NLopt polish of optimize_release() over any objective of the release (used by the
// robust aim of dispersion.hpp, so both searches share one NLopt driver).
#include <array>
#include <functional>

#include "turbojav/optimize.hpp"

namespace turbojav::detail {

/// Value to maximise at theta0 [deg], alpha0 [deg], phidot0 [rad/s].
using ReleaseObjective = std::function<double(const std::array<double, 3>&)>;

struct PolishResult {
  std::array<double, 3> x{};  ///< best release found
  double value = 0.0;         ///< objective there
  int n_evals = 0;            ///< objective evaluations
};

/// Local polish (options.local, options.local_max_evals, options.xtol_scaled) of `objective`
/// from `start` over the free variables within `bounds`, the same scaled search as the polish
/// stage of optimize_release(). @throws InvalidInput for bad bounds/fixed/options; rethrows the
/// objective's exception.
PolishResult polish_release(const ReleaseObjective& objective, const std::array<double, 3>& start,
                            const ReleaseBounds& bounds, const FixedRelease& fixed,
                            const OptimizeOptions& options);

}  // namespace turbojav::detail
