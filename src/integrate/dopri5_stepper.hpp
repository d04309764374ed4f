#pragma once
// Dormand-Prince 5(4) stepper with Hairer's 4th-order dense output and event location on the
// interpolant (private to turbojav_sim; used by Simulator::run for Method::kDopri5).
//
// It mimics the part of CVODE's CV_ONE_STEP interface the simulator loop needs: step() returns
// either the end of an accepted step or, first, the roots found inside it (landing g0 = ground
// height, apex g1 = vy, both with direction -1), each at the first point where g <= 0 to within
// kRootTol; dense() evaluates the interpolant anywhere in the current step.
#include <array>

#include "integrate/dopri5_step.hpp"

#include "turbojav/dynamics.hpp"
#include "turbojav/simulate.hpp"

namespace turbojav::detail {

class Dopri5Stepper {
 public:
  enum Flag { kStep = 0, kRoot = 1, kTstop = 2 };
  using Vec6 = std::array<double, 6>;

  void init(const FlightModel& model, const Environment& env, GroundContact ground,
            const SimOptions& o, const State& s0);
  /// Advance to the next step end or root; t and y receive the time and state there.
  /// @throws SolverError (step budget, step size underflow, persistent non-finite derivative)
  Flag step(double& t, Vec6& y);
  /// Roots found at the last kRoot return (landing, apex).
  void root_info(int found[2]) const {
    found[0] = found_[0];
    found[1] = found_[1];
  }
  /// Interpolated state at ts inside the current step [t0, t1].
  void dense(double ts, Vec6& y) const;
  void set_landed(bool landed) { landed_ = landed; }
  long n_steps() const { return n_steps_; }
  long n_rhs() const { return n_rhs_; }

 private:
  bool rhs(double t, const double* y, double* dy);
  double g(int which, const Vec6& y) const;
  void initial_step();

  const FlightModel* model_ = nullptr;
  const Environment* env_ = nullptr;
  GroundContact ground_ = GroundContact::kCentreOfMass;
  double rtol_ = 1e-9, atol_ = 1e-9, t_max_ = 60.0;
  long max_steps_ = 0;
  bool landed_ = false;

  double t0_ = 0.0, t1_ = 0.0, h_ = 0.0, t_cur_ = 0.0;
  dopri5::StepControl control_;  // PI step-size control
  bool have_step_ = false, reached_tmax_ = false;
  Vec6 y0_{}, y1_{}, k1_{}, k7_{};    // step ends; derivative at t0 and at t1 (FSAL)
  std::array<double, 5 * 6> cont_{};  // dense output coefficients: cont_[6 j + i]
  int found_[2] = {0, 0};
  long n_steps_ = 0, n_rhs_ = 0;
};

}  // namespace turbojav::detail
