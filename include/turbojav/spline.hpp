#pragma once
/// @file spline.hpp
/// @brief Natural cubic spline through K value columns sharing one strictly increasing knot vector.
#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include "turbojav/errors.hpp"

namespace turbojav {

/// Natural (zero end curvature) cubic interpolating spline of K columns on common knots.
/// Invariant: knots strictly increasing, >= 3 of them; second derivatives M solve the
/// standard tridiagonal system with M_0 = M_{n-1} = 0.
template <int K>
class NaturalSpline {
 public:
  NaturalSpline() = default;

  /// @param x knots, strictly increasing, size n >= 3
  /// @param y values, n x K
  /// @throws InvalidInput if the knots are not strictly increasing or sizes differ
  NaturalSpline(std::vector<double> x, const Eigen::Matrix<double, Eigen::Dynamic, K>& y)
      : x_(std::move(x)), y_(y) {
    const int n = static_cast<int>(x_.size());
    detail::require(n >= 3, "NaturalSpline knot count", n, ">= 3");
    detail::require(y_.rows() == n, "NaturalSpline value rows", static_cast<double>(y_.rows()),
                    "== knot count");
    for (int i = 1; i < n; ++i)
      detail::require(x_[i] > x_[i - 1], "NaturalSpline knot " + std::to_string(i), x_[i],
                      "> previous knot (strictly increasing)");
    m_.setZero(n, K);
    // Thomas algorithm on the interior equations
    // h_{i-1} M_{i-1} + 2(h_{i-1}+h_i) M_i + h_i M_{i+1} = 6 (dy_i/h_i - dy_{i-1}/h_{i-1}).
    std::vector<double> c(n, 0.0);
    Eigen::Matrix<double, Eigen::Dynamic, K> d =
        Eigen::Matrix<double, Eigen::Dynamic, K>::Zero(n, K);
    for (int i = 1; i < n - 1; ++i) {
      const double h0 = x_[i] - x_[i - 1], h1 = x_[i + 1] - x_[i];
      const double a = h0, b = 2.0 * (h0 + h1), cc = h1;
      Eigen::Matrix<double, 1, K> r =
          6.0 * ((y_.row(i + 1) - y_.row(i)) / h1 - (y_.row(i) - y_.row(i - 1)) / h0);
      const double denom = b - a * c[i - 1];
      c[i] = cc / denom;
      d.row(i) = (r - a * d.row(i - 1)) / denom;
    }
    for (int i = n - 2; i >= 1; --i) m_.row(i) = d.row(i) - c[i] * m_.row(i + 1);
    // Uniform knots (e.g. a table every 5 deg, mirrored): O(1) interval lookup.
    const double h = (x_.back() - x_.front()) / (n - 1);
    uniform_ = true;
    for (int i = 1; i < n && uniform_; ++i)
      uniform_ = std::fabs((x_[i] - x_[i - 1]) - h) <= 1e-9 * h;
    inv_h_ = 1.0 / h;
  }

  double x_min() const { return x_.front(); }
  double x_max() const { return x_.back(); }
  const std::vector<double>& knots() const { return x_; }

  /// Value (and optionally first derivative) of every column at x, x inside [x_min, x_max];
  /// outside, the end cubic is extended (callers decide the continuation).
  void eval(double x, std::array<double, K>& v, std::array<double, K>* dv = nullptr) const {
    const int i = interval(x);
    const double h = x_[i + 1] - x_[i];
    const double A = (x_[i + 1] - x) / h, B = (x - x_[i]) / h;
    const double cA = (A * A * A - A) * h * h / 6.0, cB = (B * B * B - B) * h * h / 6.0;
    for (int k = 0; k < K; ++k) {
      v[k] = A * y_(i, k) + B * y_(i + 1, k) + cA * m_(i, k) + cB * m_(i + 1, k);
      if (dv)
        (*dv)[k] = (y_(i + 1, k) - y_(i, k)) / h - (3.0 * A * A - 1.0) * h / 6.0 * m_(i, k) +
                   (3.0 * B * B - 1.0) * h / 6.0 * m_(i + 1, k);
    }
  }

  /// Second derivative of column k at x (piecewise linear in x).
  double second_derivative(double x, int k) const {
    const int i = interval(x);
    const double h = x_[i + 1] - x_[i];
    const double A = (x_[i + 1] - x) / h, B = (x - x_[i]) / h;
    return A * m_(i, k) + B * m_(i + 1, k);
  }

 private:
  /// Index i of the interval [x_i, x_{i+1}) holding x, clamped to [0, n - 2]: the same index as
  /// upper_bound(x) - 1, found in O(1) on uniform knots (one correction step each way).
  int interval(double x) const {
    const int n = static_cast<int>(x_.size());
    int i;
    if (uniform_ && x >= x_.front() && x < x_.back()) {
      i = std::clamp(static_cast<int>((x - x_.front()) * inv_h_), 0, n - 2);
      if (x < x_[i])
        --i;
      else if (x >= x_[i + 1])
        ++i;
    } else {
      i = static_cast<int>(std::upper_bound(x_.begin(), x_.end(), x) - x_.begin()) - 1;
    }
    return std::clamp(i, 0, n - 2);
  }

  std::vector<double> x_;
  bool uniform_ = false;
  double inv_h_ = 0.0;
  Eigen::Matrix<double, Eigen::Dynamic, K> y_;
  Eigen::Matrix<double, Eigen::Dynamic, K> m_;
};

}  // namespace turbojav
