// Dormand-Prince 5(4) on the state + variational equations (see variational_dopri5.hpp). The
// step is dopri5_step.hpp's, as in Dopri5Stepper::step(), and the state's error norm is the
// same, so its steps, and with them the state at every sample, are those of a Method::kDopri5
// simulation (when sens_tol_factor = 0; by construction, not by a copy of the code).
#include "variational_dopri5.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "dopri5_step.hpp"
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

namespace {
void check_inputs(const FlightModel& model, const Release& release,
                  const std::vector<double>& times, const SimOptions& o) {
  release.validate();
  o.validate();
  model.javelin.validate();
  require(o.ground == GroundContact::kCentreOfMass, "VariationalDopri5 ground contact", 1.0,
          "the centre of mass (the fit's landing; tip contact is not implemented)");
  for (size_t i = 0; i < times.size(); ++i) {
    require(std::isfinite(times[i]) && times[i] >= 0.0,
            "VariationalDopri5 times[" + std::to_string(i) + "]", times[i], ">= 0");
    if (i > 0)
      require(times[i] > times[i - 1], "VariationalDopri5 times[" + std::to_string(i) + "]",
              times[i], "> previous sample time (strictly increasing)");
  }
}
}  // namespace

// Parameter columns and the perturbed models of the effect parameters.
void VariationalDopri5::set_columns(const FlightModel& model, const VariationalParams& params) {
  first_effect_col_ = params.release ? 5 : 0;
  perturbed_.clear();
  dp_.clear();
  for (int e : params.effects) {
    require(e >= 0 && e < static_cast<int>(model.effects.size()),
            "VariationalParams::effects index", e,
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
}

// Initial state and d y0 / d p (Release::initial_state(): Vx = V0 cos theta0, Vy = V0 sin theta0).
void VariationalDopri5::initial_state(const Release& release, bool release_columns, double* y0) {
  const State s0 = release.initial_state();
  for (int i = 0; i < 6; ++i) y0[i] = s0[i];
  if (release_columns) {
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
}

// The state's error norm alone (the steps of Method::kDopri5) and, with sens_tol > 0, the
// sensitivities' in a norm of their own: a smooth flight keeps the state's steps while a kink of
// df/dy (the table's C0 continuation beyond its edge) is stepped over finely: without it the
// Jacobian loses ~5e-4 there (README, test_variational.cpp).
double VariationalDopri5::error_norm(const dopri5::StepArrays& a, double h, double rtol,
                                     double atol, double sens_tol) const {
  const int N = n_;
  const double* y0 = a.y0;
  const double* y1 = a.y1;
  double err = 0.0;
  for (int i = 0; i < 6; ++i) {
    const double e = dopri5::error_estimate(a, h, i);
    const double sk = atol + rtol * std::max(std::fabs(y0[i]), std::fabs(y1[i]));
    err += (e / sk) * (e / sk);
  }
  err = std::sqrt(err / 6.0);
  if (sens_tol > 0.0) {
    double es = 0.0;
    for (int i = 6; i < N; ++i) {
      const double e = dopri5::error_estimate(a, h, i);
      const double sk = sens_tol * (1.0 + std::max(std::fabs(y0[i]), std::fabs(y1[i])));
      es += (e / sk) * (e / sk);
    }
    err = std::max(err, std::sqrt(es / (N - 6)));
  }
  return err;
}

// One accepted step from t0 (retrying smaller steps after a rejection or a non-finite state
// derivative): fills a.y1 and the dense coefficients, updates h_next, returns the step's end.
double VariationalDopri5::accepted_step(double t0, double& h_next, const SimOptions& o,
                                        double sens_tol, const dopri5::StepArrays& a,
                                        dopri5::StepControl& control, double* cont) {
  const int N = n_;
  const double t_max = o.t_max_s;
  int bad = 0;
  for (;;) {
    if (res_.n_steps >= o.max_steps) {
      std::ostringstream os;
      os << "variational Dopri5 failed: max_steps = " << o.max_steps << " reached at t = " << t0
         << " s";
      throw SolverError(os.str(), -1, t0);
    }
    const double h = std::min(h_next, t_max - t0);
    if (h <= 16.0 * kEps * std::max(1.0, std::fabs(t0))) {
      std::ostringstream os;
      os << "variational Dopri5 failed: step size underflow (h = " << h << " s) at t = " << t0
         << " s";
      throw SolverError(os.str(), -1, t0);
    }
    // Stages; after a non-finite state derivative the rest is skipped (retry, as Dopri5Stepper).
    const double tn = (h == t_max - t0) ? t_max : t0 + h;
    const bool ok = dopri5::stages<dopri5::kDynamic>(N, t0, h, tn, a,
                                                     [&](double ts, const double* z, double* k) {
                                                       F(ts, z, k);
                                                       bool finite = true;
                                                       for (int i = 0; i < 6; ++i)
                                                         finite = finite && std::isfinite(k[i]);
                                                       return finite;
                                                     });
    if (!ok) {
      if (++bad > kMaxNonFinite) {
        std::ostringstream os;
        os << "variational Dopri5 failed: non-finite state derivative at t = " << t0 << " s";
        throw SolverError(os.str(), -1, t0);
      }
      h_next = 0.25 * h;
      continue;
    }
    const double err = error_norm(a, h, o.rtol, o.atol, sens_tol);
    if (err <= 1.0) {
      h_next = control.next_after_accept(h, err);
      dopri5::dense_coefficients<dopri5::kDynamic>(N, h, a, cont, N);
      ++res_.n_steps;
      return tn;
    }
    h_next = dopri5::StepControl::retry_after_reject(h, err);
  }
}

// The landing at z = the state and sensitivities at t_L: y(t_L) = 0 defines t_L(p), so
// dt_L/dp = -S_y / vy and dx_L/dp = S_x + vx dt_L/dp.
void VariationalDopri5::record_landing(double t_land_s, const double* z, double x0_m) {
  VariationalResult& r = res_;
  r.landed = true;
  r.flight_time_s = t_land_s;
  r.distance_m = z[kX] - x0_m;
  for (int j = 0; j < np_; ++j) {
    const double* S = z + 6 + 6 * j;
    const double dt = -S[kY] / z[kVy];
    r.ddistance_dp[j] = S[kX] + z[kVx] * dt;
  }
}

const VariationalResult& VariationalDopri5::run(const FlightModel& model, const Environment& env,
                                                const Release& release,
                                                const std::vector<double>& times,
                                                const VariationalParams& params,
                                                const SimOptions& o) {
  check_inputs(model, release, times, o);
  model_ = &model;
  env_ = &env;
  position_free_ = effects_position_free(model);
  set_columns(model, params);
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

  initial_state(release, params.release, y0);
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
      throw SolverError("variational Dopri5: non-finite state derivative at the release (t = 0 s)",
                        -1, 0.0);

  const double rtol = o.rtol, atol = o.atol, t_max = o.t_max_s;
  const double sens_tol = params.sens_tol_factor * rtol;
  // Hairer's starting step on the state, as Dopri5Stepper::initial_step().
  double h_next = dopri5::initial_step<6>(y0, k1, rtol, atol, t_max,
                                          [&](double t, const double* y, double* fy) {
                                            State sy;
                                            for (int i = 0; i < 6; ++i) sy[i] = y[i];
                                            const State d = f(t, sy, *model_);
                                            for (int i = 0; i < 6; ++i) fy[i] = d[i];
                                            return d.allFinite();
                                          });

  auto g = [](const double* y) { return y[kY]; };  // centre of mass (checked above)
  double t0 = 0.0, t1 = 0.0;
  dopri5::StepControl control;
  auto dense = [&](double ts, double* z, int ncomp) {
    const double th = (ts - t0) / (t1 - t0 > 0.0 ? t1 - t0 : 1.0);
    dopri5::dense_eval<dopri5::kDynamic>(ncomp, th, cont, N, z);
  };
  const dopri5::StepArrays arrays{y0, k1, k2, k3, k4, k5, k6, k7, yt, y1};
  std::vector<double> zs(N);
  bool landed = false;
  for (;;) {
    if (landed && next >= ns) break;
    if (t0 >= t_max) break;  // still airborne (or samples past t_max): the caller sees it
    t1 = accepted_step(t0, h_next, o, sens_tol, arrays, control, cont);

    // Landing root on the state's interpolant: Illinois regula falsi, g(a) > 0 >= g(b).
    if (!landed && g(y0) > 0.0 && g(y1) <= 0.0) {
      const double ttol = 100.0 * kEps * (std::fabs(t1) + std::fabs(t1 - t0));
      double ym[6];
      const double b = illinois_root(t0, g(y0), t1, g(y1), ttol, [&](double m) {
        dense(m, ym, 6);
        return g(ym);
      });
      landed = true;
      if (b >= t1)
        std::copy(y1, y1 + N, zs.begin());
      else
        dense(b, zs.data(), N);
      record_landing(b, zs.data(), release.x0_m);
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
