#pragma once
/// @file release.hpp
/// @brief Release conditions (V0, theta0, phi0, alpha0, phidot0, y0 at t = 0) estimated from a
/// release-camera track by fitting a low-order physical model to the noisy samples.
#include <string>

#include "turbojav/simulate.hpp"
#include "turbojav/track.hpp"

namespace turbojav {

struct ReleaseOptions {
  double sigma_pos_m = 0.0;    ///< position noise [m]; 0 = estimate from the fit residuals
  double sigma_phi_rad = 0.0;  ///< attitude noise [rad]; 0 = estimate from the fit residuals
  double g_mps2 = kStandardGravity_mps2;
  void validate() const;
};

/// Estimate with one-sigma uncertainties (same units as the fields of Release).
struct ReleaseEstimate {
  Release release;  ///< x0_m = 0 by definition of the campaign frame
  double V0_mps_std = 0, theta0_rad_std = 0, phi0_rad_std = 0, alpha0_rad_std = 0,
         phidot0_rad_s_std = 0, y0_m_std = 0;
  double rms_pos_m = 0, rms_phi_rad = 0;  ///< fit residuals
  int n_samples = 0;
  std::string message;
  std::string brief_report() const;
};

/// @throws DataError / InvalidInput when the track cannot support an estimate
ReleaseEstimate estimate_release(const Track& release_track, const ReleaseOptions& options = {});

}  // namespace turbojav
