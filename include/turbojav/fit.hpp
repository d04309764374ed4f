#pragma once
/// @file fit.hpp
/// @brief Trajectory matching over many throws: effect parameters shared by all throws, each
/// throw's release conditions refined jointly as nuisance parameters with the release-camera
/// estimate as a Gaussian prior.
///
/// Objective (weighted least squares, chi^2):
///   sum_throws [ sum_frames ((x_sim-x)^2 + (y_sim-y)^2) / s_pos^2 + (phi_sim-phi)^2 / s_phi^2
///                + (d_sim - d_tape)^2 / s_tape^2 + sum_j ((n_j - n_j,prior) / s_j,prior)^2 ]
/// with n = (V0, theta0, phi0, phidot0, y0). Solved by Levenberg-Marquardt on the block-arrow
/// normal equations (Schur complement over the per-throw blocks), throws evaluated in parallel.
/// Residuals (and so chi^2) come from CVODE simulations at FitOptions::rtol; the per-throw
/// Jacobians from one Dormand-Prince run on the variational equations (throw_jacobian(),
/// default) or from forward differences of CVODE simulations (FitOptions::jacobian).
#include <array>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "turbojav/effects.hpp"
#include "turbojav/release.hpp"
#include "turbojav/residuals.hpp"
#include "turbojav/simulate.hpp"

namespace turbojav {

/// One throw as the fit sees it.
struct FitThrow {
  int id = 0;
  Release prior;                      ///< release-camera estimate
  std::array<double, 5> prior_std{};  ///< sigma of V0, theta0, phi0, phidot0, y0 (SI, rad)
  Track flight;                       ///< field-camera track
  double tape_m = 0.0;                ///< tape distance
};

/// Build a FitThrow from a release estimate.
FitThrow make_fit_throw(int id, const ReleaseEstimate& est, const Track& flight, double tape_m);

// The fitted terms are EffectSpec (effects.hpp): canonical name and starting parameters.

/// @brief Quadratic penalty on fitted effect parameters (e.g. the roughness of a correction):
///   chi2 += lambda |R p|^2,  p = FitResult::params[first .. first + R.cols()),
/// i.e. rows sqrt(lambda) R p appended to the residuals: they enter chi^2 (and so the LM
/// acceptance test and BIC), the normal equations (V += lambda R^T R, gradient += lambda R^T R p)
/// and the Gauss-Newton covariance (the penalised one, (J^T J + lambda R^T R)^-1, the Bayesian
/// band of a smoothing spline). They are not counted in n_residuals. lambda = 0: no penalty.
struct FitPenalty {
  int first = 0;         ///< index of the first penalised parameter in the flat parameter list
  Eigen::MatrixXd rows;  ///< R, m x (number of penalised parameters), e.g. second differences
  double lambda = 0.0;   ///< weight, >= 0
};

/// @brief Measurement model of the field camera: the "instrument" terms that compete with the
/// physical effects in analyze. They act on the comparison of simulation and track, never on
/// the flight:
///   t_file = time_scale t_true + time_offset_s,   (x, y)_file = pos_scale (x, y)_true
/// (positions about the ground point below the release, the track's origin), so the simulation
/// is sampled at t_true = (t_file - time_offset_s) / time_scale and its x, y are multiplied by
/// pos_scale before the residual. The tape and the release camera are separate instruments.
struct FieldInstrument {
  double time_scale = 1.0;     ///< field track times / true times [-] (> 0)
  double pos_scale = 1.0;      ///< field track positions / true positions [-] (> 0)
  double time_offset_s = 0.0;  ///< field track time at the true release instant [s]
  double true_time_s(double t_file_s) const { return (t_file_s - time_offset_s) / time_scale; }
  bool neutral() const { return time_scale == 1.0 && pos_scale == 1.0 && time_offset_s == 0.0; }
};

/// The instrument terms, each with one parameter: field_time_scale (scale),
/// field_pos_scale (scale), field_time_offset (offset_s).
inline std::vector<std::string> instrument_names() {
  return {"field_time_scale", "field_pos_scale", "field_time_offset"};
}
inline bool is_instrument_name(const std::string& name) {
  for (auto& n : instrument_names())
    if (n == name) return true;
  return false;
}
/// Parameter name of an instrument term ("scale" or "offset_s"). @throws InvalidInput
std::string instrument_param_name(const std::string& name);
/// Neutral parameter of an instrument term (1 for a scale, 0 for the offset).
double instrument_neutral(const std::string& name);
/// The instrument of the given terms at the given parameters (one each, in order).
/// @throws InvalidInput on an unknown name, a non-positive scale or a size mismatch
FieldInstrument field_instrument(const std::vector<std::string>& names,
                                 const std::vector<double>& params);

/// @brief The field track as the true instrument would have recorded it: t_true, positions
/// divided by pos_scale, phi unchanged; samples before the release instant (t_true < 0) dropped.
Track corrected_track(const Track& file_track, const FieldInstrument& instrument);

struct FitProblem {
  FlightModel base_model;  ///< nominal model (its effects are kept fixed)
  Environment env;
  std::vector<FitThrow> throws;
  std::vector<EffectSpec> effects;  ///< fitted terms, appended to base_model.effects
  /// Fitted field-camera terms (instrument_names(), `initial` = one value or empty for the
  /// neutral one); their parameters follow the effects' in FitResult::params.
  std::vector<EffectSpec> instruments;
  TrackNoise noise;            ///< sigma of the flight-track samples
  double tape_sigma_m = 0.05;  ///< sigma of a tape distance
  bool refine_release = true;  ///< false: releases held at their priors
  std::vector<Release> start;  ///< starting releases (warm start); empty = the priors
  std::vector<FitPenalty>
      penalties;  ///< quadratic penalties on the effect parameters (none: plain LSQ)
  void validate() const;
};

/// How fit() computes each throw's Jacobian.
enum class FitJacobian {
  kVariational,       ///< throw_jacobian(): Dopri5 on state + variational equations, 1 run
  kForwardDifference  ///< forward differences of CVODE simulations, 1 per parameter
};

/// The method as spelt in JSON / on a command line: "variational", "forward_difference".
inline std::string fit_jacobian_name(FitJacobian j) {
  return j == FitJacobian::kVariational ? "variational" : "forward_difference";
}
/// @throws InvalidInput naming the accepted spellings
inline FitJacobian fit_jacobian_from_name(const std::string& s) {
  if (s == "variational") return FitJacobian::kVariational;
  if (s == "forward_difference") return FitJacobian::kForwardDifference;
  throw InvalidInput("fit jacobian = '" + s + "', need 'variational' or 'forward_difference'");
}

struct FitOptions {
  int max_iterations = 40;  ///< Levenberg-Marquardt iterations
  double rtol = 1e-9;       ///< simulation tolerance used inside the fit
  double ftol = 1e-7;       ///< stop when chi^2 falls by less than this fraction
  int threads = 0;          ///< 0 = all cores
  bool verbose = false;     ///< progress on stderr
  /// Jacobian method. Variational: ~7x cheaper than forward differences and ~700x more
  /// accurate (benchmarks/jacobian_results.md); a throw whose variational run fails falls back
  /// to forward differences.
  FitJacobian jacobian = FitJacobian::kVariational;
  void validate() const;
};

struct FitResult {
  bool converged = false;
  std::string message;
  std::vector<std::string> param_names;    ///< "<effect>.<param>", e.g. "pitch_damping_quadratic.k"
  std::vector<double> params, params_std;  ///< std: Gauss-Newton, scaled by the reduced chi^2
  Eigen::MatrixXd covariance;
  std::vector<Release> releases;       ///< refined, in throw order
  std::vector<double> chi2_per_throw;  ///< flight + tape part of chi^2 per throw
  double chi2 = 0.0;                   ///< total, priors (and penalties) included
  double chi2_penalty = 0.0;   ///< the penalties' part of chi2 (0 without FitProblem::penalties)
  double chi2_tracks = 0.0;    ///< flight-track part only
  long n_track_residuals = 0;  ///< number of flight-track residuals
  long n_residuals = 0;        ///< all residuals, priors included
  double reduced_chi2 = 0.0;
  double bic = 0.0;             ///< chi2 + P ln(n_residuals) (nuisance count is common)
  double rms_normalised = 0.0;  ///< sqrt(chi2_tracks / n_track_residuals): 1 = noise level
  int iterations = 0;
  long n_simulations = 0;         ///< CVODE simulations (residuals, forward differences)
  long n_variational_runs = 0;    ///< variational Dopri5 runs (one per throw Jacobian)
  long n_jacobian_fallbacks = 0;  ///< throw Jacobians that fell back to forward differences
  std::string brief_report() const;
};

/// @throws InvalidInput on an invalid problem, SolverError if every attempt fails
FitResult fit(const FitProblem& problem, const FitOptions& options = {});

/// Simulated outputs of one throw and their Jacobian.
struct ThrowJacobian {
  /// x_m, y_m, phi_rad at each sample time (3 k, 3 k + 1, 3 k + 2), then the landing
  /// distance (size 3 n + 1)
  Eigen::VectorXd outputs;
  /// d outputs / d (V0_mps, theta0_rad, phi0_rad, phidot0_rad_s, y0_m, then every parameter of
  /// each fitted effect in order); (3 n + 1) x (5 + P)
  Eigen::MatrixXd jacobian;
  long n_steps = 0, n_rhs = 0;
};

/// @brief Outputs and Jacobian of one throw from one Dormand-Prince 5(4) run on the state and
/// its variational equations S' = (df/dy) S + df/dp, S(0) = d state0 / d release (error test on
/// the state, so the state takes the steps of Method::kDopri5). Samples beyond the landing
/// continue below the ground, as predict_throw() does; the distance row is
/// dx_L/dp = S_x + vx dt_L/dp with dt_L/dp = -S_y / vy at the landing root (centre of mass).
/// @param model          model including the fitted effects
/// @param sample_times_s increasing, >= 0 (the flight track's frame times)
/// @param fitted_effects indices into model.effects whose parameters are columns
/// @param rtol           rtol = atol of the integration
/// @throws InvalidInput on bad input, SolverError if the run fails or does not land
ThrowJacobian throw_jacobian(const FlightModel& model, const Environment& env,
                             const Release& release, const std::vector<double>& sample_times_s,
                             const std::vector<int>& fitted_effects, double rtol = 1e-9);

// model_with_effects(): effects.hpp.

}  // namespace turbojav
