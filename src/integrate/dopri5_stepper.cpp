// Dormand-Prince 5(4) (Hairer, Norsett & Wanner, Solving ODEs I, sec. II.5 and II.6: the
// DOPRI5 coefficients, its 4th-order continuous extension and the PI step-size control; the
// constants are in dopri5_tableau.hpp).
// Plain arrays of 6 and no allocation per step: the cost is the 6 RHS evaluations of a step.
#include "dopri5_stepper.hpp"

#include "dopri5_tableau.hpp"
#include "illinois_root.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace turbojav::detail {
using namespace dopri5;  // the tableau and step-control constants (dopri5_tableau.hpp)

bool Dopri5Stepper::rhs(double t, const Vec6& y, Vec6& dy) {
  State s;
  for (int i = 0; i < 6; ++i) s[i] = y[i];
  const State d = state_derivative(*model_, *env_, t, s);
  ++n_rhs_;
  bool finite = true;
  for (int i = 0; i < 6; ++i) {
    dy[i] = d[i];
    finite = finite && std::isfinite(d[i]);
  }
  return finite;
}

double Dopri5Stepper::g(int which, const Vec6& y) const {
  if (which == 1) return y[kVy];
  if (landed_) return 1.0;  // once landed, the ground root is switched off (as with CVODE)
  return ground_ == GroundContact::kTip ? y[kY] + model_->javelin.com_from_tip_m * std::sin(y[kPhi])
                                        : y[kY];
}

void Dopri5Stepper::init(const FlightModel& model, const Environment& env, GroundContact ground,
                         const SimOptions& o, const State& s0) {
  model_ = &model;
  env_ = &env;
  ground_ = ground;
  rtol_ = o.rtol;
  atol_ = o.atol;
  t_max_ = o.t_max_s;
  max_steps_ = o.max_steps;
  landed_ = false;
  have_step_ = false;
  reached_tmax_ = false;
  n_steps_ = n_rhs_ = 0;
  facold_ = 1e-4;
  t0_ = t1_ = t_cur_ = 0.0;
  for (int i = 0; i < 6; ++i) y0_[i] = y1_[i] = s0[i];
  if (!rhs(0.0, y0_, k1_))
    throw SolverError("Dopri5: non-finite state derivative at the release (t = 0 s)", -1, 0.0);
  k7_ = k1_;
  initial_step();
}

// Hairer's starting step: h ~ 0.01 |y| / |f|, then one explicit Euler step bounds f'.
void Dopri5Stepper::initial_step() {
  double dnf = 0.0, dny = 0.0;
  for (int i = 0; i < 6; ++i) {
    const double sk = atol_ + rtol_ * std::fabs(y0_[i]);
    dnf += (k1_[i] / sk) * (k1_[i] / sk);
    dny += (y0_[i] / sk) * (y0_[i] / sk);
  }
  double h = (dnf <= 1e-10 || dny <= 1e-10) ? 1e-6 : std::sqrt(dny / dnf) * 0.01;
  h = std::min(h, t_max_);
  Vec6 y, f;
  for (int i = 0; i < 6; ++i) y[i] = y0_[i] + h * k1_[i];
  double der2 = 0.0;
  if (rhs(h, y, f)) {
    for (int i = 0; i < 6; ++i) {
      const double sk = atol_ + rtol_ * std::fabs(y0_[i]);
      der2 += ((f[i] - k1_[i]) / sk) * ((f[i] - k1_[i]) / sk);
    }
    der2 = std::sqrt(der2) / h;
  }
  const double der12 = std::max(std::fabs(der2), std::sqrt(dnf));
  const double h1 = der12 <= 1e-15 ? std::max(1e-6, std::fabs(h) * 1e-3) : std::pow(0.01 / der12, 0.2);
  h_ = std::min({100.0 * h, h1, t_max_});
}

void Dopri5Stepper::dense(double ts, Vec6& y) const {
  const double th = (ts - t0_) / (t1_ - t0_ > 0.0 ? t1_ - t0_ : 1.0), th1 = 1.0 - th;
  for (int i = 0; i < 6; ++i)
    y[i] = cont_[0][i] +
           th * (cont_[1][i] + th1 * (cont_[2][i] + th * (cont_[3][i] + th1 * cont_[4][i])));
}

Dopri5Stepper::Flag Dopri5Stepper::step(double& t, Vec6& y) {
  if (!have_step_) {
    // One accepted step from (t1_, y1_) with derivative k7_ (first same as last).
    t0_ = t1_;
    y0_ = y1_;
    k1_ = k7_;
    if (t0_ >= t_max_) {
      t = t0_;
      y = y0_;
      return kTstop;
    }
    int bad = 0;
    Vec6 k2, k3, k4, k5, k6, k7, yt, y5;
    for (;;) {
      if (n_steps_ >= max_steps_) {
        std::ostringstream os;
        os << "Dopri5 failed: max_steps = " << max_steps_ << " reached at t = " << t0_
           << " s (loosen rtol or raise max_steps)";
        throw SolverError(os.str(), -1, t0_);
      }
      double h = std::min(h_, t_max_ - t0_);
      if (h <= 16.0 * kEps * std::max(1.0, std::fabs(t0_))) {
        std::ostringstream os;
        os << "Dopri5 failed: step size underflow (h = " << h << " s) at t = " << t0_ << " s";
        throw SolverError(os.str(), -1, t0_);
      }
      const Vec6& y0 = y0_;
      const Vec6& k1 = k1_;
      bool ok = true;
      for (int i = 0; i < 6; ++i) yt[i] = y0[i] + h * a21 * k1[i];
      ok = rhs(t0_ + c2 * h, yt, k2) && ok;
      for (int i = 0; i < 6; ++i) yt[i] = y0[i] + h * (a31 * k1[i] + a32 * k2[i]);
      ok = ok && rhs(t0_ + c3 * h, yt, k3);
      for (int i = 0; ok && i < 6; ++i) yt[i] = y0[i] + h * (a41 * k1[i] + a42 * k2[i] + a43 * k3[i]);
      ok = ok && rhs(t0_ + c4 * h, yt, k4);
      for (int i = 0; ok && i < 6; ++i)
        yt[i] = y0[i] + h * (a51 * k1[i] + a52 * k2[i] + a53 * k3[i] + a54 * k4[i]);
      ok = ok && rhs(t0_ + c5 * h, yt, k5);
      for (int i = 0; ok && i < 6; ++i)
        yt[i] = y0[i] + h * (a61 * k1[i] + a62 * k2[i] + a63 * k3[i] + a64 * k4[i] + a65 * k5[i]);
      const double tn = (h == t_max_ - t0_) ? t_max_ : t0_ + h;
      ok = ok && rhs(tn, yt, k6);
      for (int i = 0; ok && i < 6; ++i)
        y5[i] = y0[i] + h * (a71 * k1[i] + a73 * k3[i] + a74 * k4[i] + a75 * k5[i] + a76 * k6[i]);
      ok = ok && rhs(tn, y5, k7);
      if (!ok) {
        // Recoverable like CVODE's RHS return 1: retry with a smaller step.
        if (++bad > kMaxNonFinite) {
          std::ostringstream os;
          os << "Dopri5 failed: non-finite state derivative at t = " << t0_ << " s";
          throw SolverError(os.str(), -1, t0_);
        }
        h_ = 0.25 * h;
        continue;
      }
      double err = 0.0;
      for (int i = 0; i < 6; ++i) {
        const double e = h * (e1 * k1[i] + e3 * k3[i] + e4 * k4[i] + e5 * k5[i] + e6 * k6[i] + e7 * k7[i]);
        const double sk = atol_ + rtol_ * std::max(std::fabs(y0[i]), std::fabs(y5[i]));
        err += (e / sk) * (e / sk);
      }
      err = std::sqrt(err / 6.0);
      const double fac11 = std::pow(err, kExpo);
      if (err <= 1.0) {
        double fac = fac11 / std::pow(facold_, kBeta) / kSafe;
        fac = std::clamp(fac, 1.0 / kFacMax, 1.0 / kFacMin);
        facold_ = std::max(err, 1e-4);
        for (int i = 0; i < 6; ++i) {
          const double dy = y5[i] - y0[i], bspl = h * k1[i] - dy;
          cont_[0][i] = y0[i];
          cont_[1][i] = dy;
          cont_[2][i] = bspl;
          cont_[3][i] = dy - h * k7[i] - bspl;
          cont_[4][i] = h * (d1 * k1[i] + d3 * k3[i] + d4 * k4[i] + d5 * k5[i] + d6 * k6[i] + d7 * k7[i]);
        }
        t1_ = tn;
        y1_ = y5;
        k7_ = k7;
        h_ = h / fac;
        ++n_steps_;
        break;
      }
      h_ = h / std::min(1.0 / kFacMin, fac11 / kSafe);
    }
    have_step_ = true;
    t_cur_ = t0_;
  }

  // Roots in (t_cur_, t1_] on the interpolant, earliest first.
  Vec6 yc;
  if (t_cur_ == t0_) yc = y0_; else dense(t_cur_, yc);
  const double ttol = 100.0 * kEps * (std::fabs(t1_) + std::fabs(t1_ - t0_));
  double t_root = std::numeric_limits<double>::infinity();
  int f[2] = {0, 0};
  for (int w = 0; w < 2; ++w) {
    const double ga = g(w, yc), gb = g(w, y1_);
    if (!(ga > 0.0 && gb <= 0.0)) continue;
    Vec6 ym;
    const double b = illinois_root(t_cur_, ga, t1_, gb, ttol, [&](double m) {
      dense(m, ym);
      return g(w, ym);
    });
    if (b < t_root - ttol) {
      t_root = b;
      f[0] = f[1] = 0;
      f[w] = 1;
    } else if (std::fabs(b - t_root) <= ttol) {
      f[w] = 1;
    }
  }
  if (t_root < t1_ || (f[0] || f[1])) {
    found_[0] = f[0];
    found_[1] = f[1];
    t_cur_ = t_root;
    t = t_root;
    if (t_root >= t1_) {
      y = y1_;
      have_step_ = false;  // root at the step end: the next call takes a new step
    } else {
      dense(t_root, y);
    }
    return kRoot;
  }
  have_step_ = false;
  t_cur_ = t1_;
  t = t1_;
  y = y1_;
  return t1_ >= t_max_ ? kTstop : kStep;
}

}  // namespace turbojav::detail
