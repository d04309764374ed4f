#pragma once
/// @file aero_table.hpp
/// @brief AeroTable: the measured Cd, Cl, Cm(alpha [, Re]) as a mirrored natural cubic spline,
/// with an explicit continuation beyond the measured alpha range.
///
/// Symmetry: Cd(-a) = Cd(a) (even), Cl(-a) = -Cl(a), Cm(-a) = -Cm(a) (odd). The table rows
/// (alpha >= 0) are mirrored and one natural spline is laid through the mirrored points. A
/// measured Cl or Cm at alpha = 0 is a balance offset: it is kept (cl0_offset(), cm0_offset())
/// but the spline uses 0 there.
///
/// Reynolds dependence (optional): c(a, Re) = c(a) + dc/dlnRe(a) * ln(Re / Re_ref), the slopes
/// splined with the same symmetry.
///
/// Beyond the measured range |alpha| > a_e (a_e = last row, 50 deg for the campaign) the
/// coefficients continue by a cross-flow model anchored at the edge: with normal and axial
/// coefficients CN = Cl cos a + Cd sin a, CA = Cd cos a - Cl sin a at a_e,
///   CN(a) = CN_e sin^2 a / sin^2 a_e,  CA(a) = CA_e cos a / cos a_e,  Cm(a) = Cm_e CN(a)/CN_e
/// (centre of pressure held at its edge position), so Cl -> 0 and Cd -> CN_e / sin^2 a_e at
/// 90 deg, drag stays positive tail-first, and every coefficient is continuous at a_e.
/// Simulations count the time spent there (SimResult::time_beyond_table_s).
#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "turbojav/errors.hpp"
#include "turbojav/spline.hpp"
#include "turbojav/units.hpp"

namespace turbojav {

/// Plain columns of an aero table as read from CSV (angles in degrees, rows alpha >= 0).
struct AeroTableData {
  std::vector<double> alpha_deg;  ///< strictly increasing, >= 0, at least 3 rows
  std::vector<double> cd, cl, cm;
  /// Optional Reynolds slopes (all three empty, or all the size of alpha_deg).
  std::vector<double> dcd_dlnre, dcl_dlnre, dcm_dlnre;
  double re_ref = 0.0;  ///< reference Re of the slopes; 0 when there are none
};

/// Coefficients at one flow state.
struct AeroCoefficients {
  double cd = 0.0, cl = 0.0, cm = 0.0;
};

class AeroTable {
 public:
  AeroTable() = default;

  /// @throws InvalidInput on unsorted/duplicate alpha, negative alpha, size mismatch, non-finite
  explicit AeroTable(AeroTableData data) : data_(std::move(data)) {
    const auto& a = data_.alpha_deg;
    const size_t n = a.size();
    detail::require(n >= 2, "AeroTable rows", static_cast<double>(n), ">= 2");
    auto same = [&](const std::vector<double>& v, const char* name) {
      detail::require(v.size() == n, std::string("AeroTable column ") + name + " size",
                      static_cast<double>(v.size()), "== number of alpha rows");
      for (size_t i = 0; i < n; ++i)
        detail::require(std::isfinite(v[i]),
                        std::string("AeroTable ") + name + "[" + std::to_string(i) + "]", v[i],
                        "a finite number");
    };
    same(a, "alpha_deg");
    same(data_.cd, "Cd");
    same(data_.cl, "Cl");
    same(data_.cm, "Cm");
    detail::require(a[0] >= 0.0, "AeroTable alpha_deg[0]", a[0], ">= 0 (rows are mirrored)");
    for (size_t i = 1; i < n; ++i)
      detail::require(a[i] > a[i - 1], "AeroTable alpha_deg[" + std::to_string(i) + "]", a[i],
                      "> previous alpha (sorted, no duplicates)");
    detail::require(a.back() < 89.0, "AeroTable last alpha_deg", a.back(), "< 89");
    has_re_ = !data_.dcd_dlnre.empty() || !data_.dcl_dlnre.empty() || !data_.dcm_dlnre.empty();
    if (has_re_) {
      same(data_.dcd_dlnre, "dCd_dlnRe");
      same(data_.dcl_dlnre, "dCl_dlnRe");
      same(data_.dcm_dlnre, "dCm_dlnRe");
      detail::require(std::isfinite(data_.re_ref) && data_.re_ref > 0.0, "AeroTable Re_ref",
                      data_.re_ref, "> 0 when Reynolds slopes are given");
    }
    // Mirrored points: -a_{n-1} .. -a_1, [0], a_1 .. a_{n-1}; a row at 0 is used once with
    // odd coefficients forced to 0.
    const bool has_zero = a[0] == 0.0;
    std::vector<double> x;
    std::vector<std::array<double, 6>> rows;
    auto row = [&](size_t i, double sign) {
      std::array<double, 6> r{data_.cd[i], sign * data_.cl[i], sign * data_.cm[i], 0, 0, 0};
      if (has_re_)
        r = {r[0],
             r[1],
             r[2],
             data_.dcd_dlnre[i],
             sign * data_.dcl_dlnre[i],
             sign * data_.dcm_dlnre[i]};
      return r;
    };
    for (size_t j = n; j-- > (has_zero ? 1 : 0);) {
      x.push_back(-deg_to_rad(a[j]));
      rows.push_back(row(j, -1.0));
    }
    if (has_zero) {
      x.push_back(0.0);
      auto r = row(0, 1.0);
      r[1] = r[2] = r[4] = r[5] = 0.0;
      rows.push_back(r);
    }
    for (size_t j = has_zero ? 1 : 0; j < n; ++j) {
      x.push_back(deg_to_rad(a[j]));
      rows.push_back(row(j, 1.0));
    }
    Eigen::Matrix<double, Eigen::Dynamic, 6> y(static_cast<int>(x.size()), 6);
    for (size_t i = 0; i < rows.size(); ++i)
      for (int k = 0; k < 6; ++k) y(static_cast<int>(i), k) = rows[i][k];
    spline_ = NaturalSpline<6>(x, y);
    edge_rad_ = deg_to_rad(a.back());
  }

  const AeroTableData& data() const { return data_; }
  bool has_reynolds() const { return has_re_; }
  /// Largest measured |alpha| [rad].
  double alpha_edge_rad() const { return edge_rad_; }
  /// Measured Cl, Cm at alpha = 0 (balance offsets, not used by the spline); 0 if no such row.
  double cl0_offset() const { return data_.alpha_deg[0] == 0.0 ? data_.cl[0] : 0.0; }
  double cm0_offset() const { return data_.alpha_deg[0] == 0.0 ? data_.cm[0] : 0.0; }

  /// @brief Coefficients at angle of attack alpha [rad] (any value, wrapped) and Reynolds
  /// number re (ignored without slopes; must be > 0 with them).
  AeroCoefficients eval(double alpha_rad, double re = 0.0) const {
    const double a = (alpha_rad > -kPi && alpha_rad <= kPi) ? alpha_rad : wrap_pi(alpha_rad);
    const double aa = std::fabs(a);
    if (aa <= edge_rad_) return at(a, re);
    const double s = a < 0.0 ? -1.0 : 1.0;
    const AeroCoefficients e = at(edge_rad_, re);
    const double se = std::sin(edge_rad_), ce = std::cos(edge_rad_);
    const double cn_e = e.cl * ce + e.cd * se, ca_e = e.cd * ce - e.cl * se;
    const double sa = std::sin(aa), ca = std::cos(aa);
    const double cn = cn_e * sa * sa / (se * se);
    const double cax = ca_e * ca / ce;
    AeroCoefficients c;
    c.cd = cn * sa + cax * ca;
    c.cl = s * (cn * ca - cax * sa);
    c.cm = s * (cn_e != 0.0 ? e.cm * cn / cn_e : e.cm);
    return c;
  }

  /// True if |alpha| (wrapped) lies beyond the measured range.
  bool beyond_range(double alpha_rad) const { return std::fabs(wrap_pi(alpha_rad)) > edge_rad_; }

  /// Spline second derivative of column k (0 Cd, 1 Cl, 2 Cm) at alpha [rad] (inside range).
  double second_derivative(double alpha_rad, int k) const {
    return spline_.second_derivative(alpha_rad, k);
  }

 private:
  AeroCoefficients at(double a, double re) const {
    std::array<double, 6> v;
    spline_.eval(a, v);
    AeroCoefficients c{v[0], v[1], v[2]};
    if (has_re_ && re > 0.0) {
      const double l = std::log(re / data_.re_ref);
      c.cd += v[3] * l;
      c.cl += v[4] * l;
      c.cm += v[5] * l;
    }
    return c;
  }

  AeroTableData data_;
  NaturalSpline<6> spline_;
  double edge_rad_ = 0.0;
  bool has_re_ = false;
};

}  // namespace turbojav
