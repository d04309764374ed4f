#pragma once
// Dormand-Prince 5(4) on the state and its variational equations (private to turbojav_sim; the
// fit's Jacobians, fit.cpp).
//
// z = (y, S_0, ..., S_{np-1}), S_j = d y / d p_j, integrated together:
//   y' = f(t, y; p),   S_j' = (df/dy) S_j + df/dp_j,   S_j(0) = d y0 / d p_j.
// Parameters, in this order: the release (V0, theta0, phi0, phidot0, y0; through y0 =
// Release::initial_state() analytically, df/dp = 0) when `release` is set, then every parameter
// of each effect model.effects[e], e in `effects` (through df/dp, S(0) = 0).
// df/dy by forward differences of state_derivative() on the rows that are not exact (rows 0, 1,
// 4 of f = (Vx, Vy, ax, ay, phidot, phiddot) are), df/dp by forward differences of
// state_derivative() with the effect rebuilt by Effect::with_params(). Every hook of an Effect
// (wind, coefficients, loads) acts inside the RHS, so every effect parameter is covered.
//
// Tableau, starting step and PI controller of Dopri5Stepper. The error test sees the 6 state
// components (as Dopri5Stepper) and, in a separate norm with a looser tolerance, the
// sensitivities (VariationalParams::sens_tol_factor): in a smooth flight the state then takes
// the steps of a Method::kDopri5 simulation, and where df/dy jumps (the table's continuation
// beyond its measured range is only C0) the steps are refined for the sensitivities. Samples
// and the landing root come from Hairer's dense output of all components. Like predict_throw()
// (continue_past_ground), the flight continues below the ground to the last sample time; the
// landing distance x_L - x0 (centre of mass at y = 0, as in the fit) and its derivative
//   dt_L/dp = -S_y / vy,  dx_L/dp = S_x + vx dt_L/dp.
#include <vector>

#include <Eigen/Core>

#include "integrate/dopri5_step.hpp"
#include "turbojav/dynamics.hpp"
#include "turbojav/simulate.hpp"

namespace turbojav::detail {

/// Which parameters get a sensitivity column.
struct VariationalParams {
  bool release = true;       ///< the 5 release parameters first
  std::vector<int> effects;  ///< indices into model.effects; every parameter of each
  /// Sensitivities in the error test too, with tolerance sens_tol_factor x rtol relative to
  /// (1 + |S|), in a norm of their own (the step is the smaller of the two). 0: the state only,
  /// and then the state takes exactly the steps of Method::kDopri5.
  double sens_tol_factor = 100.0;
};

struct VariationalResult {
  bool landed = false;
  double distance_m = 0.0;  ///< landing x minus x0 (NaN if not landed by t_max_s)
  double flight_time_s = 0.0;
  /// state at sample k: row k (n x 6); its sensitivities: rows 6k .. 6k+5 of sens (6n x np)
  Eigen::Matrix<double, Eigen::Dynamic, 6, Eigen::RowMajor> states;
  Eigen::MatrixXd sens;
  Eigen::RowVectorXd ddistance_dp;  ///< d distance / d p (1 x np)
  long n_steps = 0, n_rhs = 0;
};

/// Reusable workspace (buffers kept between runs). Not thread-safe: one per thread.
class VariationalDopri5 {
 public:
  /// Integrate with o.rtol, o.atol, o.max_steps, o.t_max_s; samples at `times`
  /// (increasing, >= 0), continued below ground to reach every one.
  /// @throws InvalidInput for a bad release/options/effect index or o.ground = kTip,
  /// SolverError on integrator
  /// failure (step budget, step underflow, persistent non-finite derivative, non-finite
  /// sensitivities)
  const VariationalResult& run(const FlightModel& model, const Environment& env,
                               const Release& release, const std::vector<double>& times,
                               const VariationalParams& params, const SimOptions& o);

 private:
  void F(double t, const double* z, double* dz);  // state + variational RHS
  State f(double t, const State& s, const FlightModel& m);
  // The passes of run(), in order.
  void set_columns(const FlightModel& model, const VariationalParams& params);
  void initial_state(const Release& release, bool release_columns, double* y0);
  double accepted_step(double t0, double& h_next, const SimOptions& o, double sens_tol,
                       const dopri5::StepArrays& a, dopri5::StepControl& control, double* cont);
  double error_norm(const dopri5::StepArrays& a, double h, double rtol, double atol,
                    double sens_tol) const;
  void record_landing(double t_land_s, const double* z, double x0_m);

  const FlightModel* model_ = nullptr;
  const Environment* env_ = nullptr;
  std::vector<FlightModel> perturbed_;  // model with effect parameter j moved by dp_[j]
  std::vector<double> dp_;
  int np_ = 0, n_ = 0, first_effect_col_ = 0;
  bool position_free_ = true;  // no term depends on x, y: columns 0, 1 of df/dy are zero
  std::vector<double> buf_;    // stages, step ends, dense coefficients
  VariationalResult res_;
};

/// True if every effect of the model is one of effects.hpp's library terms (none of which
/// depends on the position), so the columns d f / d x and d f / d y are zero. A new library
/// term belongs in this list (variational_dopri5.cpp) once it is known not to read s[kX], s[kY].
bool effects_position_free(const FlightModel& model);

}  // namespace turbojav::detail
