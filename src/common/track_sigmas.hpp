#pragma once
// A track sample's position sigmas along the world's x and y, from its sigmas along and across
// the javelin's axis at its attitude: the diagonal of the rotated covariance (the x-y
// correlation dropped, for fits that treat x and y apart: the release estimate's polynomials,
// the timebase check's y(t)). Fits that can take the correlation whiten with the rotation
// itself (loop/sample_weights.hpp). The track must carry both columns.
#include <cmath>
#include <cstddef>

#include "turbojav/track.hpp"

namespace turbojav::detail {

inline double sigma_x_m(const Track& t, size_t k) {
  return std::hypot(t.sigma_along_m[k] * std::cos(t.phi_rad[k]),
                    t.sigma_cross_m[k] * std::sin(t.phi_rad[k]));
}

inline double sigma_y_m(const Track& t, size_t k) {
  return std::hypot(t.sigma_along_m[k] * std::sin(t.phi_rad[k]),
                    t.sigma_cross_m[k] * std::cos(t.phi_rad[k]));
}

}  // namespace turbojav::detail
