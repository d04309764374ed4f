// Dormand-Prince 5(4) on the state + variational equations (see variational_dopri5.hpp). The
// state part repeats Dopri5Stepper::step() operation for operation, so its steps, and with them
// the state at every sample, are those of a Method::kDopri5 simulation.
#include "variational_dopri5.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "dopri5_tableau.hpp"
#include "illinois_root.hpp"

namespace turbojav::detail {
using namespace dopri5;

namespace {
// Forward-difference step of the RHS, relative: ~sqrt(eps) balances truncation and rounding.
constexpr double kRelStep = 1.5e-8;
// Rounded so that (x + h) - x == h exactly.
double fd_step(double x) {
  const double h = kRelStep * std::max(1.0, std::fabs(x));
  volatile double xh = x + h;
  return xh - x;
}
}  // namespace

bool effects_position_free(const FlightModel& model) {
  for (const auto& e : model.effects)
    if (e->depends_on_position()) return false;  // then df/dx, df/dy are differenced too
  return true;                                   // (2 more RHS per stage, still exact)
}

State VariationalDopri5::f(double t, const State& s, const FlightModel& m) {
  ++res_.n_rhs;
  return state_derivative(m, *env_, t, s);
}

// dz = (f, J S_0 + df/dp_0, ...). Rows 0, 1, 4 of f are Vx, Vy, phidot: their Jacobian rows are
// exact unit rows and they do not depend on any parameter; rows 2, 3, 5 are differenced.
void VariationalDopri5::F(double t, const double* z, double* dz) {
  State s;
  for (int i = 0; i < 6; ++i) s[i] = z[i];
  const State f0 = f(t, s, *model_);
  for (int i = 0; i < 6; ++i) dz[i] = f0[i];
  double J[3][6] = {};  // rows ax, ay, phiddot
  for (int c = position_free_ ? 2 : 0; c < 6; ++c) {
    State sp = s;
    const double h = fd_step(s[c]);
    sp[c] = s[c] + h;
    const State fp = f(t, sp, *model_);
    J[0][c] = (fp[kVx] - f0[kVx]) / h;
    J[1][c] = (fp[kVy] - f0[kVy]) / h;
    J[2][c] = (fp[kPhidot] - f0[kPhidot]) / h;
  }
  for (int j = 0; j < np_; ++j) {
    const double* S = z + 6 + 6 * j;
    double* d = dz + 6 + 6 * j;
    d[kX] = S[kVx];
    d[kY] = S[kVy];
    d[kPhi] = S[kPhidot];
    double a[3];
    for (int r = 0; r < 3; ++r) {
      double acc = 0.0;
      for (int c = 0; c < 6; ++c) acc += J[r][c] * S[c];
      a[r] = acc;
    }
    if (j >= first_effect_col_) {
      const int q = j - first_effect_col_;
      const State fq = f(t, s, perturbed_[q]);
      a[0] += (fq[kVx] - f0[kVx]) / dp_[q];
      a[1] += (fq[kVy] - f0[kVy]) / dp_[q];
      a[2] += (fq[kPhidot] - f0[kPhidot]) / dp_[q];
    }
    d[kVx] = a[0];
    d[kVy] = a[1];
    d[kPhidot] = a[2];
  }
}

const VariationalResult& VariationalDopri5::run(const FlightModel& model, const Environment& env,
                                                const Release& release,
                                                const std::vector<double>& times,
                                                const VariationalParams& params,
                                                const SimOptions& o) {
  release.validate();
  o.validate();
  model.javelin.validate();
  require(o.ground == GroundContact::kCentreOfMass, "VariationalDopri5 ground contact", 1.0,
          "the centre of mass (the fit's landing; tip contact is not implemented)");
  for (size_t i = 0; i < times.size(); ++i) {
    require(std::isfinite(times[i]) && times[i] >= 0.0, "VariationalDopri5 times[" + std::to_string(i) + "]",
            times[i], ">= 0");
    if (i > 0)
      require(times[i] > times[i - 1], "VariationalDopri5 times[" + std::to_string(i) + "]", times[i],
              "> previous sample time (strictly increasing)");
  }
  model_ = &model;
  env_ = &env;
  position_free_ = effects_position_free(model);

  // Parameter columns and the perturbed models of the effect parameters.
  first_effect_col_ = params.release ? 5 : 0;
  perturbed_.clear();
  dp_.clear();
  for (int e : params.effects) {
    require(e >= 0 && e < static_cast<int>(model.effects.size()), "VariationalParams::effects index", e,
            "0 <= index < " + std::to_string(model.effects.size()));
    const std::vector<double> p = model.effects[e]->params();
    for (size_t q = 0; q < p.size(); ++q) {
      std::vector<double> pp = p;
      const double h = fd_step(p[q]);
      pp[q] = p[q] + h;
      FlightModel m = model;
      m.effects[e] = model.effects[e]->with_params(pp);
      perturbed_.push_back(std::move(m));
      dp_.push_back(h);
    }
  }
  np_ = first_effect_col_ + static_cast<int>(dp_.size());
  n_ = 6 + 6 * np_;
  const int N = n_;

  VariationalResult& r = res_;
  r = VariationalResult{};
  const int ns = static_cast<int>(times.size());
  r.states.resize(ns, 6);
  r.sens.resize(6 * ns, np_);
  r.ddistance_dp = Eigen::RowVectorXd::Zero(np_);
  r.distance_m = std::numeric_limits<double>::quiet_NaN();

  // Buffers: y0 y1 k1..k7 yt cont[0..4].
  buf_.assign(static_cast<size_t>(15) * N, 0.0);
  double* y0 = buf_.data();
  double* y1 = y0 + N;
  double* k1 = y1 + N;
  double* k2 = k1 + N;
  double* k3 = k2 + N;
  double* k4 = k3 + N;
  double* k5 = k4 + N;
  double* k6 = k5 + N;
  double* k7 = k6 + N;
  double* yt = k7 + N;
  double* cont = yt + N;  // 5 x N

  // Initial state and d y0 / d p (Release::initial_state(): Vx = V0 cos theta0, Vy = V0 sin theta0).
  const State s0 = release.initial_state();
  for (int i = 0; i < 6; ++i) y0[i] = s0[i];
  if (params.release) {
    const double ct = std::cos(release.theta0_rad), st = std::sin(release.theta0_rad);
    double* S = y0 + 6;
    S[6 * 0 + kVx] = ct;
    S[6 * 0 + kVy] = st;
    S[6 * 1 + kVx] = -release.V0_mps * st;
    S[6 * 1 + kVy] = release.V0_mps * ct;
    S[6 * 2 + kPhi] = 1.0;
    S[6 * 3 + kPhidot] = 1.0;
    S[6 * 4 + kY] = 1.0;
  }
  int next = 0;
  auto emit = [&](const double* z) {
    for (int i = 0; i < 6; ++i) r.states(next, i) = z[i];
    for (int j = 0; j < np_; ++j)
      for (int i = 0; i < 6; ++i) r.sens(6 * next + i, j) = z[6 + 6 * j + i];
    ++next;
  };
  while (next < ns && times[next] <= 0.0) emit(y0);

  F(0.0, y0, k1);
  for (int i = 0; i < 6; ++i)
    if (!std::isfinite(k1[i]))
      throw SolverError("variational Dopri5: non-finite state derivative at the release (t = 0 s)", -1, 0.0);

  const double rtol = o.rtol, atol = o.atol, t_max = o.t_max_s;
  const double sens_tol = params.sens_tol_factor * rtol;
  // Hairer's starting step on the state, as Dopri5Stepper::initial_step().
  double h_next;
  {
    double dnf = 0.0, dny = 0.0;
    for (int i = 0; i < 6; ++i) {
      const double sk = atol + rtol * std::fabs(y0[i]);
      dnf += (k1[i] / sk) * (k1[i] / sk);
      dny += (y0[i] / sk) * (y0[i] / sk);
    }
    double h = (dnf <= 1e-10 || dny <= 1e-10) ? 1e-6 : std::sqrt(dny / dnf) * 0.01;
    h = std::min(h, t_max);
    State y;
    for (int i = 0; i < 6; ++i) y[i] = y0[i] + h * k1[i];
    const State fy = f(h, y, *model_);
    double der2 = 0.0;
    if (fy.allFinite()) {
      for (int i = 0; i < 6; ++i) {
        const double sk = atol + rtol * std::fabs(y0[i]);
        der2 += ((fy[i] - k1[i]) / sk) * ((fy[i] - k1[i]) / sk);
      }
      der2 = std::sqrt(der2) / h;
    }
    const double der12 = std::max(std::fabs(der2), std::sqrt(dnf));
    const double h1 =
        der12 <= 1e-15 ? std::max(1e-6, std::fabs(h) * 1e-3) : std::pow(0.01 / der12, 0.2);
    h_next = std::min({100.0 * h, h1, t_max});
  }

  auto g = [](const double* y) { return y[kY]; };  // centre of mass (checked above)
  double t0 = 0.0, t1 = 0.0, facold = 1e-4;
  auto dense = [&](double ts, double* z, int ncomp) {
    const double th = (ts - t0) / (t1 - t0 > 0.0 ? t1 - t0 : 1.0), th1 = 1.0 - th;
    for (int i = 0; i < ncomp; ++i)
      z[i] = cont[i] + th * (cont[N + i] + th1 * (cont[2 * N + i] +
                                                  th * (cont[3 * N + i] + th1 * cont[4 * N + i])));
  };
  std::vector<double> zs(N);
  bool landed = false;
  for (;;) {
    if (landed && next >= ns) break;
    if (t0 >= t_max) break;  // still airborne (or samples past t_max): the caller sees it
    int bad = 0;
    for (;;) {
      if (r.n_steps >= o.max_steps) {
        std::ostringstream os;
        os << "variational Dopri5 failed: max_steps = " << o.max_steps << " reached at t = " << t0 << " s";
        throw SolverError(os.str(), -1, t0);
      }
      const double h = std::min(h_next, t_max - t0);
      if (h <= 16.0 * kEps * std::max(1.0, std::fabs(t0))) {
        std::ostringstream os;
        os << "variational Dopri5 failed: step size underflow (h = " << h << " s) at t = " << t0 << " s";
        throw SolverError(os.str(), -1, t0);
      }
      // Stages; after a non-finite state derivative the rest is skipped (retry, as Dopri5Stepper).
      bool ok = true;
      auto stage = [&](double ts, const double* z, double* k) {
        if (!ok) return;
        F(ts, z, k);
        for (int i = 0; i < 6; ++i) ok = ok && std::isfinite(k[i]);
      };
      for (int i = 0; i < N; ++i) yt[i] = y0[i] + h * a21 * k1[i];
      stage(t0 + c2 * h, yt, k2);
      for (int i = 0; ok && i < N; ++i) yt[i] = y0[i] + h * (a31 * k1[i] + a32 * k2[i]);
      stage(t0 + c3 * h, yt, k3);
      for (int i = 0; ok && i < N; ++i) yt[i] = y0[i] + h * (a41 * k1[i] + a42 * k2[i] + a43 * k3[i]);
      stage(t0 + c4 * h, yt, k4);
      for (int i = 0; ok && i < N; ++i)
        yt[i] = y0[i] + h * (a51 * k1[i] + a52 * k2[i] + a53 * k3[i] + a54 * k4[i]);
      stage(t0 + c5 * h, yt, k5);
      for (int i = 0; ok && i < N; ++i)
        yt[i] = y0[i] + h * (a61 * k1[i] + a62 * k2[i] + a63 * k3[i] + a64 * k4[i] + a65 * k5[i]);
      const double tn = (h == t_max - t0) ? t_max : t0 + h;
      stage(tn, yt, k6);
      for (int i = 0; ok && i < N; ++i)
        y1[i] = y0[i] + h * (a71 * k1[i] + a73 * k3[i] + a74 * k4[i] + a75 * k5[i] + a76 * k6[i]);
      stage(tn, y1, k7);
      if (!ok) {
        if (++bad > kMaxNonFinite) {
          std::ostringstream os;
          os << "variational Dopri5 failed: non-finite state derivative at t = " << t0 << " s";
          throw SolverError(os.str(), -1, t0);
        }
        h_next = 0.25 * h;
        continue;
      }
      double err = 0.0;  // the state: alone, the steps of Method::kDopri5
      for (int i = 0; i < 6; ++i) {
        const double e = h * (e1 * k1[i] + e3 * k3[i] + e4 * k4[i] + e5 * k5[i] + e6 * k6[i] + e7 * k7[i]);
        const double sk = atol + rtol * std::max(std::fabs(y0[i]), std::fabs(y1[i]));
        err += (e / sk) * (e / sk);
      }
      err = std::sqrt(err / 6.0);
      // The sensitivities, in their own norm, so that a smooth flight keeps the state's steps
      // while a kink of df/dy (the table's C0 continuation beyond its edge) is stepped over
      // finely: without it the Jacobian loses ~5e-4 there (README, test_variational.cpp).
      if (sens_tol > 0.0) {
        double es = 0.0;
        for (int i = 6; i < N; ++i) {
          const double e = h * (e1 * k1[i] + e3 * k3[i] + e4 * k4[i] + e5 * k5[i] + e6 * k6[i] + e7 * k7[i]);
          const double sk = sens_tol * (1.0 + std::max(std::fabs(y0[i]), std::fabs(y1[i])));
          es += (e / sk) * (e / sk);
        }
        err = std::max(err, std::sqrt(es / (N - 6)));
      }
      const double fac11 = std::pow(err, kExpo);
      if (err <= 1.0) {
        double fac = fac11 / std::pow(facold, kBeta) / kSafe;
        fac = std::clamp(fac, 1.0 / kFacMax, 1.0 / kFacMin);
        facold = std::max(err, 1e-4);
        for (int i = 0; i < N; ++i) {
          const double dy = y1[i] - y0[i], bspl = h * k1[i] - dy;
          cont[i] = y0[i];
          cont[N + i] = dy;
          cont[2 * N + i] = bspl;
          cont[3 * N + i] = dy - h * k7[i] - bspl;
          cont[4 * N + i] = h * (d1 * k1[i] + d3 * k3[i] + d4 * k4[i] + d5 * k5[i] + d6 * k6[i] + d7 * k7[i]);
        }
        t1 = tn;
        h_next = h / fac;
        ++r.n_steps;
        break;
      }
      h_next = h / std::min(1.0 / kFacMin, fac11 / kSafe);
    }

    // Landing root on the state's interpolant: Illinois regula falsi, g(a) > 0 >= g(b).
    if (!landed && g(y0) > 0.0 && g(y1) <= 0.0) {
      const double ttol = 100.0 * kEps * (std::fabs(t1) + std::fabs(t1 - t0));
      double ym[6];
      const double b = illinois_root(t0, g(y0), t1, g(y1), ttol, [&](double m) {
        dense(m, ym, 6);
        return g(ym);
      });
      landed = true;
      r.landed = true;
      r.flight_time_s = b;
      if (b >= t1) std::copy(y1, y1 + N, zs.begin()); else dense(b, zs.data(), N);
      const double* z = zs.data();
      r.distance_m = z[kX] - release.x0_m;
      // y(t_L) = 0 defines t_L(p): dt_L/dp = -S_y / vy, dx_L/dp = S_x + vx dt_L/dp.
      for (int j = 0; j < np_; ++j) {
        const double* S = z + 6 + 6 * j;
        const double dt = -S[kY] / z[kVy];
        r.ddistance_dp[j] = S[kX] + z[kVx] * dt;
      }
    }
    // Samples in (t0, t1], below the ground too (continue_past_ground).
    for (; next < ns && times[next] <= t1;) {
      dense(times[next], zs.data(), N);
      emit(zs.data());
    }
    t0 = t1;
    std::copy(y1, y1 + N, y0);
    std::copy(k7, k7 + N, k1);
  }
  if (next < ns) {  // stopped at t_max: only the samples reached
    r.states.conservativeResize(next, 6);
    r.sens.conservativeResize(6 * next, np_);
  }
  if (!r.sens.allFinite() || !r.ddistance_dp.allFinite())
    throw SolverError("variational Dopri5: non-finite sensitivities", -1, t0);
  return r;
}

}  // namespace turbojav::detail
