#pragma once
// The weights of a flight track's samples in trajectory matching (fit(), the discrepancy's
// linearisation): per sample a whitening of the position error and of the attitude error.
//
// With the tracker's per-frame sigmas (Track::sigma_along_m, sigma_cross_m, sigma_phi_rad) the
// position error is anisotropic, sigma_along along the javelin's axis at the measured attitude
// phi_k and sigma_cross across it, so the two position rows become
//   r_along = ( dx cos phi_k + dy sin phi_k) / sigma_along,
//   r_cross = (-dx sin phi_k + dy cos phi_k) / sigma_cross,
// and the attitude row dphi / sigma_phi. A column that is absent falls back to the pooled noise
// (TrackNoise), so a track without sigmas gives the plain rows dx / pos_m, dy / pos_m,
// dphi / phi_rad exactly. The rows are a rotation of the plain ones: chi^2 is the same sum of
// independent unit-variance terms when the sigmas are right.
#include <Eigen/Dense>
#include <cmath>
#include <vector>

#include "turbojav/residuals.hpp"
#include "turbojav/track.hpp"

namespace turbojav::detail {

class SampleWeights {
 public:
  SampleWeights(const Track& t, const TrackNoise& pooled) {
    const size_t n = t.size();
    const bool along = t.sigma_along_m.size() == n, cross = t.sigma_cross_m.size() == n;
    const bool phi = t.sigma_phi_rad.size() == n;
    anisotropic_ = along || cross;
    w_.resize(n);
    sx_.resize(n);
    sy_.resize(n);
    sphi_.resize(n);
    for (size_t k = 0; k < n; ++k) {
      const double sa = along ? t.sigma_along_m[k] : pooled.pos_m;
      const double sc = cross ? t.sigma_cross_m[k] : pooled.pos_m;
      Eigen::Matrix2d w = Eigen::Matrix2d::Zero();
      if (anisotropic_) {
        const double c = std::cos(t.phi_rad[k]), s = std::sin(t.phi_rad[k]);
        w << c / sa, s / sa, -s / sc, c / sc;
      }
      w_[k] = w;
      sx_[k] = sa;  // isotropic: x with sa, y with sc (both the pooled noise without columns)
      sy_[k] = sc;
      sphi_[k] = phi ? t.sigma_phi_rad[k] : pooled.phi_rad;
    }
  }
  /// Whitened (rows 2k, 2k+1 of positions; the attitude row) from raw errors of sample k.
  void apply(size_t k, double dx, double dy, double dphi, double& r0, double& r1,
             double& r2) const {
    if (anisotropic_) {
      const Eigen::Matrix2d& w = w_[k];
      r0 = w(0, 0) * dx + w(0, 1) * dy;
      r1 = w(1, 0) * dx + w(1, 1) * dy;
    } else {  // divisions, bit for bit the rows of a fit without sigmas
      r0 = dx / sx_[k];
      r1 = dy / sy_[k];
    }
    r2 = dphi / sphi_[k];
  }
  /// The same on three raw Jacobian rows (x, y, phi of sample k), in place.
  template <class Rows>
  void apply_rows(size_t k, Rows&& x, Rows&& y, Rows&& phi) const {
    if (anisotropic_) {
      const Eigen::Matrix2d& w = w_[k];
      const Eigen::RowVectorXd rx = x, ry = y;
      x = w(0, 0) * rx + w(0, 1) * ry;
      y = w(1, 0) * rx + w(1, 1) * ry;
    } else {
      x /= sx_[k];
      y /= sy_[k];
    }
    phi /= sphi_[k];
  }
  /// The track carries along/cross sigmas (its position rows are rotated).
  bool anisotropic() const { return anisotropic_; }

 private:
  std::vector<Eigen::Matrix2d, Eigen::aligned_allocator<Eigen::Matrix2d>> w_;
  std::vector<double> sx_, sy_, sphi_;
  bool anisotropic_ = false;
};

}  // namespace turbojav::detail
