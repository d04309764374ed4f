// Dormand-Prince 5(4) (Hairer, Norsett & Wanner, Solving ODEs I, sec. II.5 and II.6: the
// DOPRI5 coefficients, its 4th-order continuous extension and the PI step-size control; the
// constants are in dopri5_tableau.hpp).
// Plain arrays of 6 and no allocation per step: the cost is the 6 RHS evaluations of a step.
// The step itself (stages, error estimate, dense output, step control) is dopri5_step.hpp's.
#include "dopri5_stepper.hpp"

#include "dopri5_step.hpp"
#include "illinois_root.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace turbojav::detail {
using namespace dopri5;  // the tableau and step-control constants (dopri5_tableau.hpp)

bool Dopri5Stepper::rhs(double t, const double* y, double* dy) {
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
  control_ = dopri5::StepControl{};
  t0_ = t1_ = t_cur_ = 0.0;
  for (int i = 0; i < 6; ++i) y0_[i] = y1_[i] = s0[i];
  if (!rhs(0.0, y0_.data(), k1_.data()))
    throw SolverError("Dopri5: non-finite state derivative at the release (t = 0 s)", -1, 0.0);
  k7_ = k1_;
  initial_step();
}

// Hairer's starting step (dopri5_step.hpp).
void Dopri5Stepper::initial_step() {
  h_ = dopri5::initial_step<6>(
      y0_.data(), k1_.data(), rtol_, atol_, t_max_,
      [this](double t, const double* y, double* f) { return rhs(t, y, f); });
}

void Dopri5Stepper::dense(double ts, Vec6& y) const {
  const double th = (ts - t0_) / (t1_ - t0_ > 0.0 ? t1_ - t0_ : 1.0);
  dopri5::dense_eval<6>(6, th, cont_.data(), 6, y.data());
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
      const double tn = (h == t_max_ - t0_) ? t_max_ : t0_ + h;
      const dopri5::StepArrays a{y0_.data(), k1_.data(), k2.data(), k3.data(), k4.data(),
                                 k5.data(),  k6.data(),  k7.data(), yt.data(), y5.data()};
      const bool ok = dopri5::stages<6>(
          6, t0_, h, tn, a,
          [this](double ts, const double* z, double* k) { return rhs(ts, z, k); });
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
        const double e = dopri5::error_estimate(a, h, i);
        const double sk = atol_ + rtol_ * std::max(std::fabs(y0_[i]), std::fabs(y5[i]));
        err += (e / sk) * (e / sk);
      }
      err = std::sqrt(err / 6.0);
      if (err <= 1.0) {
        h_ = control_.next_after_accept(h, err);
        dopri5::dense_coefficients<6>(6, h, a, cont_.data(), 6);
        t1_ = tn;
        y1_ = y5;
        k7_ = k7;
        ++n_steps_;
        break;
      }
      h_ = dopri5::StepControl::retry_after_reject(h, err);
    }
    have_step_ = true;
    t_cur_ = t0_;
  }

  // Roots in (t_cur_, t1_] on the interpolant, earliest first.
  Vec6 yc;
  if (t_cur_ == t0_)
    yc = y0_;
  else
    dense(t_cur_, yc);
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
