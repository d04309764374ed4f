#pragma once
// One Dormand-Prince 5(4) step, written once (Hairer, Norsett & Wanner, Solving ODEs I,
// sec. II.4-II.6; constants in dopri5_tableau.hpp): the six stages and the 5th-order solution,
// the embedded error estimate, Hairer's 4th-order dense output, the PI step-size control and the
// starting step. Templates over the number of components N (kDynamic: given at run time), used
// by the flight stepper (dopri5_stepper.cpp, N = 6), the variational integrator of the fit's
// Jacobians (variational_dopri5.cpp, 6 + 6 np at run time) and benchmarks/bench_jacobian.cpp
// (N = 42): "the same steps" holds by construction, operation for operation. Each caller keeps
// its own error norm (which components, which tolerances) and root finding.
// Private to turbojav_sim (and its benchmarks).
#include <algorithm>
#include <array>
#include <cmath>

#include "integrate/dopri5_tableau.hpp"

namespace turbojav::detail::dopri5 {

/// N of a size known only at run time.
constexpr int kDynamic = 0;

/// Number of components: N when fixed at compile time, else n.
template <int N>
constexpr int size_of(int n) {
  if constexpr (N > 0) {
    return N;
  } else {
    return n;
  }
}

/// The arrays of one step, n components each: y0 and k1 = f(t0, y0) in, the rest out.
struct StepArrays {
  const double* y0;
  const double* k1;
  double *k2, *k3, *k4, *k5, *k6, *k7;
  double* yt;  ///< scratch: the stages' arguments
  double* y1;  ///< the 5th-order solution at the step's end
};

/// @brief The six stages of one step of size h from (t0, y0): k2 .. k7 and y1 at tn (tn is
/// t0 + h, or exactly the end time when the step ends there). k7 = f(tn, y1) (first same as
/// last: the next step's k1).
/// @param rhs bool(double t, const double* z, double* k): k = f(t, z); false when the derivative
/// is not finite, after which the remaining stages are skipped (the caller retries smaller)
/// @return false if a stage's derivative was not finite
template <int N, class Rhs>
bool stages(int n_components, double t0, double h, double tn, const StepArrays& a, Rhs&& rhs) {
  const int n = size_of<N>(n_components);
  const double* y0 = a.y0;
  const double* k1 = a.k1;
  double *k2 = a.k2, *k3 = a.k3, *k4 = a.k4, *k5 = a.k5, *k6 = a.k6, *k7 = a.k7;
  double *yt = a.yt, *y1 = a.y1;
  bool ok = true;
  auto stage = [&](double ts, const double* z, double* k) {
    if (ok) ok = rhs(ts, z, k);
  };
  for (int i = 0; i < n; ++i) yt[i] = y0[i] + h * a21 * k1[i];
  stage(t0 + c2 * h, yt, k2);
  for (int i = 0; ok && i < n; ++i) yt[i] = y0[i] + h * (a31 * k1[i] + a32 * k2[i]);
  stage(t0 + c3 * h, yt, k3);
  for (int i = 0; ok && i < n; ++i) yt[i] = y0[i] + h * (a41 * k1[i] + a42 * k2[i] + a43 * k3[i]);
  stage(t0 + c4 * h, yt, k4);
  for (int i = 0; ok && i < n; ++i)
    yt[i] = y0[i] + h * (a51 * k1[i] + a52 * k2[i] + a53 * k3[i] + a54 * k4[i]);
  stage(t0 + c5 * h, yt, k5);
  for (int i = 0; ok && i < n; ++i)
    yt[i] = y0[i] + h * (a61 * k1[i] + a62 * k2[i] + a63 * k3[i] + a64 * k4[i] + a65 * k5[i]);
  stage(tn, yt, k6);
  for (int i = 0; ok && i < n; ++i)
    y1[i] = y0[i] + h * (a71 * k1[i] + a73 * k3[i] + a74 * k4[i] + a75 * k5[i] + a76 * k6[i]);
  stage(tn, y1, k7);
  return ok;
}

/// Embedded error estimate of component i (5th minus 4th order): h sum_j e_j k_j.
inline double error_estimate(const StepArrays& a, double h, int i) {
  return h *
         (e1 * a.k1[i] + e3 * a.k3[i] + e4 * a.k4[i] + e5 * a.k5[i] + e6 * a.k6[i] + e7 * a.k7[i]);
}

/// Coefficients of the dense output of an accepted step: cont[j * stride + i], j = 0 .. 4.
template <int N>
void dense_coefficients(int n_components, double h, const StepArrays& a, double* cont, int stride) {
  const int n = size_of<N>(n_components);
  for (int i = 0; i < n; ++i) {
    const double dy = a.y1[i] - a.y0[i], bspl = h * a.k1[i] - dy;
    cont[i] = a.y0[i];
    cont[stride + i] = dy;
    cont[2 * stride + i] = bspl;
    cont[3 * stride + i] = dy - h * a.k7[i] - bspl;
    cont[4 * stride + i] = h * (d1 * a.k1[i] + d3 * a.k3[i] + d4 * a.k4[i] + d5 * a.k5[i] +
                                d6 * a.k6[i] + d7 * a.k7[i]);
  }
}

/// The dense output at theta = (t - t0) / (t1 - t0) in [0, 1] (the caller forms theta).
template <int N>
void dense_eval(int n_components, double th, const double* cont, int stride, double* z) {
  const int n = size_of<N>(n_components);
  const double th1 = 1.0 - th;
  for (int i = 0; i < n; ++i)
    z[i] = cont[i] + th * (cont[stride + i] +
                           th1 * (cont[2 * stride + i] +
                                  th * (cont[3 * stride + i] + th1 * cont[4 * stride + i])));
}

/// PI step-size control of DOPRI5 (safety kSafe, factor limits, beta kBeta).
struct StepControl {
  double facold = 1e-4;  ///< error norm of the last accepted step (at least 1e-4)
  /// Step h accepted with error norm err <= 1: the next step size.
  double next_after_accept(double h, double err) {
    const double fac11 = std::pow(err, kExpo);
    double fac = fac11 / std::pow(facold, kBeta) / kSafe;
    fac = std::clamp(fac, 1.0 / kFacMax, 1.0 / kFacMin);
    facold = std::max(err, 1e-4);
    return h / fac;
  }
  /// Step h rejected with error norm err > 1: the size to retry with.
  static double retry_after_reject(double h, double err) {
    return h / std::min(1.0 / kFacMin, std::pow(err, kExpo) / kSafe);
  }
};

/// @brief Hairer's starting step on N components: h ~ 0.01 |y| / |f|, then one explicit Euler
/// step bounds f' (weights atol + rtol |y0_i|), at most t_max.
/// @param rhs as for stages(); called once, at (h, y0 + h k1)
template <int N, class Rhs>
double initial_step(const double* y0, const double* k1, double rtol, double atol, double t_max,
                    Rhs&& rhs) {
  static_assert(N > 0, "the starting step sees a fixed number of components");
  double dnf = 0.0, dny = 0.0;
  for (int i = 0; i < N; ++i) {
    const double sk = atol + rtol * std::fabs(y0[i]);
    dnf += (k1[i] / sk) * (k1[i] / sk);
    dny += (y0[i] / sk) * (y0[i] / sk);
  }
  double h = (dnf <= 1e-10 || dny <= 1e-10) ? 1e-6 : std::sqrt(dny / dnf) * 0.01;
  h = std::min(h, t_max);
  std::array<double, N> y, f;
  for (int i = 0; i < N; ++i) y[i] = y0[i] + h * k1[i];
  double der2 = 0.0;
  if (rhs(h, y.data(), f.data())) {
    for (int i = 0; i < N; ++i) {
      const double sk = atol + rtol * std::fabs(y0[i]);
      der2 += ((f[i] - k1[i]) / sk) * ((f[i] - k1[i]) / sk);
    }
    der2 = std::sqrt(der2) / h;
  }
  const double der12 = std::max(std::fabs(der2), std::sqrt(dnf));
  const double h1 =
      der12 <= 1e-15 ? std::max(1e-6, std::fabs(h) * 1e-3) : std::pow(0.01 / der12, 0.2);
  return std::min({100.0 * h, h1, t_max});
}

}  // namespace turbojav::detail::dopri5
