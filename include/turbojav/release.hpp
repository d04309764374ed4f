#pragma once
/// @file release.hpp
/// @brief Release conditions (V0, theta0, phi0, alpha0, phidot0, y0 at t = 0) estimated from a
/// release-camera track by fitting a low-order physical model to the noisy samples.
///
/// Method kEngine (default): the engine's own flight model (javelin, aero table, effects of the
/// given FlightModel; simulation A when it has none) is integrated from the trial release and
/// sampled at the track's time stamps; Levenberg-Marquardt adjusts
///   p = (V0, theta0, phi0, phidot0, y0, dx [, ax, ay] [, c2 [, c3]])
/// to minimise the weighted squared residuals
///   sum_i [(x_i - x_sim(t_i) - dx - ax t_i^2/2)^2 + (y_i - y_sim(t_i) - ay t_i^2/2)^2] / s_pos^2
///       + (phi_i - phi_sim(t_i) - c2 t_i^2 - c3 t_i^3)^2 / s_phi^2 .
/// dx is a nuisance offset of the camera's x origin (the release is reported with x0 = 0).
/// The correction terms absorb what the model may lack over the window: ax, ay a constant
/// extra acceleration [m/s^2]; 2 c2 an extra pitch acceleration at t = 0 [rad/s^2] (e.g. pitch
/// damping missing from the nominal model gives 2 c2 of order 10 rad/s^2, which would bias
/// phidot0 by ~c2 T if left out) and c3 its drift. Which terms enter is chosen by BIC
/// (chi^2 + n_par ln n_res, noise fixed from the richest fit) over the six combinations
/// {none, ax+ay} x {none, c2, c2+c3}, restricted by ReleaseOptions (default: ax, ay and c2
/// always fitted, BIC decides c3; see always_fit_accel and min_pitch_terms for why).
/// Noise: s_pos, s_phi are the given sigmas, or estimated from the residuals of the richest
/// fit (RSS / (n - n_par) per channel). Uncertainties: the Gauss-Newton covariance
/// (J^T J)^-1 of the weighted residuals, scaled by max(1, chi^2 / dof).
///
/// Method kPolynomial: x(t), y(t) polynomials of a common order (2 or 3), phi(t) of order
/// 2 + min_pitch_terms .. 4,
/// each order chosen by BIC; V0, theta0 from the slopes at t = 0; uncertainties by linear
/// propagation of the least-squares covariance scaled by the residual variance. Kept as the
/// model-free comparison and as the start of the engine fit.
#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "turbojav/campaign.hpp"
#include "turbojav/simulate.hpp"
#include "turbojav/status.hpp"
#include "turbojav/track.hpp"

namespace turbojav {

/// The release as the engine's 5-vectors order it (the release fit's first five parameters,
/// ReleaseEstimate::covariance, the campaign fit's per-throw block):
/// (V0 [m/s], theta0 [rad], phi0 [rad], phidot0 [rad/s], y0 [m]).
using ReleaseVector = Eigen::Matrix<double, 5, 1>;

/// @brief r packed as a ReleaseVector (x0_m is not part of it).
inline ReleaseVector release_vector(const Release& r) {
  ReleaseVector v;
  v << r.V0_mps, r.theta0_rad, r.phi0_rad, r.phidot0_rad_s, r.y0_m;
  return v;
}

/// @brief The release of the first five entries of p (any Eigen vector of size >= 5), with
/// x0_m = 0 (the campaign frame). Not validated: call Release::validate().
template <class Derived>
Release release_from_vector(const Eigen::MatrixBase<Derived>& p) {
  Release r;
  r.V0_mps = p[0];
  r.theta0_rad = p[1];
  r.phi0_rad = p[2];
  r.phidot0_rad_s = p[3];
  r.y0_m = p[4];
  r.x0_m = 0.0;
  return r;
}

enum class ReleaseMethod { kEngine, kPolynomial };

struct ReleaseOptions {
  double sigma_pos_m = 0.0;    ///< position noise [m]; 0 = estimate from the fit residuals
  double sigma_phi_rad = 0.0;  ///< attitude noise [rad]; 0 = estimate from the fit residuals
  double g_mps2 = kStandardGravity_mps2;  ///< gravity of the fit (overrides Environment::g_mps2)
  ReleaseMethod method = ReleaseMethod::kEngine;  ///< engine fit or model-free polynomials
  bool fit_x_offset = true;        ///< fit a nuisance offset of the x origin (release keeps x0 = 0)
  bool select_corrections = true;  ///< false: no correction terms beyond the ones always fitted
  /// ax, ay always in the model (default). Aerodynamic errors of the nominal model (wind,
  /// scaled or offset coefficients) change the acceleration over the window by ~0.5 m/s^2,
  /// below what BIC detects at 2 mm noise (sd(a) ~ 0.5 m/s^2), yet they bias theta0 by
  /// ~a T / (2 V) ~ 0.1 deg, 5x the engine-only sd: measured rms error/std of theta0 was 6.4
  /// with a 4 m/s wind when they were left to BIC.
  bool always_fit_accel = true;
  /// Pitch correction terms always in the model (0, 1 = c2, 2 = c2 + c3); BIC chooses beyond.
  /// Default 1: a pitch moment missing from the model (damping, Cm error) that is too small
  /// for BIC to detect would still bias phidot0 by ~1 sigma(c2) T with an unduly small
  /// reported std (post-selection bias; measured rms error/std of phidot0 was 4.3 with 0).
  int min_pitch_terms = 1;
  int max_iterations = 40;  ///< Levenberg-Marquardt iterations per candidate model
  /// Samples farther than this x the robust sd (1.4826 MAD) from a flexible polynomial
  /// (order 3 in x, y; 4 in phi) are glitches and ignored, if they are at most 5 % + 1 of the
  /// track (more are reported, not removed); 0 = keep every sample.
  double outlier_threshold = 6.0;
  void validate() const;
};

/// Estimate with one-sigma uncertainties (same units as the fields of Release).
struct ReleaseEstimate {
  /// Status::kOk (an estimate that cannot be made throws instead; the message lists the notes,
  /// e.g. glitches ignored).
  Status status = Status::kOk;
  Release release;  ///< x0_m = 0 by definition of the campaign frame
  double V0_mps_std = 0, theta0_rad_std = 0, phi0_rad_std = 0, alpha0_rad_std = 0,
         phidot0_rad_s_std = 0, y0_m_std = 0;
  double rms_pos_m = 0, rms_phi_rad = 0;  ///< fit residuals
  int n_samples = 0;                      ///< samples used (t >= 0, outliers removed)
  std::string message;
  std::string brief_report() const;

  // --- additions (fit details) ---
  std::string method;  ///< "engine" or "polynomial"
  std::string terms;   ///< model terms chosen, e.g. "dx + c2"
  /// Covariance of (V0 [m/s], theta0 [rad], phi0 [rad], phidot0 [rad/s], y0 [m]).
  Eigen::Matrix<double, 5, 5> covariance = Eigen::Matrix<double, 5, 5>::Zero();
  double sigma_pos_m = 0, sigma_phi_rad = 0;  ///< noise of the weights (a median sample)
  bool noise_estimated = false;               ///< true if those came from the residuals
  double chi2_reduced = 0;                    ///< chi^2 / dof of the chosen fit with those weights
  double x_offset_m = 0, x_offset_m_std = 0;  ///< nuisance x origin offset (0 if not fitted)
  /// Correction terms (0 when not selected): extra pitch acceleration at t = 0 [rad/s^2]
  /// and extra accelerations [m/s^2] relative to the model.
  double pitch_accel_correction_rad_s2 = 0, pitch_accel_correction_rad_s2_std = 0;
  double accel_correction_x_mps2 = 0, accel_correction_y_mps2 = 0;
  int iterations = 0;  ///< LM iterations of the chosen fit
  int n_outliers = 0;  ///< glitches ignored (see ReleaseOptions::outlier_threshold)
};

/// @brief Estimate with the default nominal model: default_javelin(), default_aero_table(),
/// no effects, air 20 C / 101325 Pa (use the four-argument form for a campaign's air).
/// A track with per-sample sigmas (sigma_along_m and sigma_cross_m; sigma_phi_rad) is fitted
/// with them as relative weights (each over the track's median), the overall noise level still
/// sigma_pos_m / sigma_phi_rad (given or estimated); without them every sample weighs alike.
/// @throws DataError / InvalidInput when the track cannot support an estimate
ReleaseEstimate estimate_release(const Track& release_track, const ReleaseOptions& options = {});

/// @brief Estimate with the given model and surroundings (kEngine) — e.g. the campaign's
/// reduced table and field air. @throws DataError (too few samples at t >= 0, bad track),
/// InvalidInput (options), SolverError if no trial release can be integrated
ReleaseEstimate estimate_release(const Track& release_track, const FlightModel& model,
                                 const Environment& env, const ReleaseOptions& options = {});

/// @brief The estimate as JSON text (what `jav_sim release --json` prints): V0_mps, theta0_deg,
/// phi0_deg, alpha0_deg, phidot0_rad_s, y0_m, each with a _std twin, x0_m, and the fit details
/// (method, terms, n_samples, n_outliers, rms_pos_m, rms_phi_deg, sigma_pos_m, sigma_phi_deg,
/// noise_estimated, chi2_reduced, x_offset_m[_std], pitch_accel_correction_rad_s2[_std],
/// accel_correction_x_mps2, accel_correction_y_mps2, covariance_V0_theta0_phi0_phidot0_y0_SI,
/// message). Full precision. @param indent as nlohmann::json::dump (-1 = one line)
std::string release_estimate_json(const ReleaseEstimate& estimate, int indent = -1);

/// What estimate_campaign_releases() needs besides the campaign (`jav_sim release DIR`).
struct CampaignReleaseOptions {
  ReleaseOptions release;  ///< per-throw estimation options
  /// Nominal model: its javelin reduces the tunnel and flies; its aero table is used only when
  /// aero_given (else the campaign's wind_tunnel.csv, reduced); its effects are ignored.
  FlightModel model;
  bool aero_given = false;
  std::string aero_source;         ///< the given table's name in the result (aero_given)
  std::optional<Environment> env;  ///< surroundings; unset: the campaign's field air
};

/// The release estimates of every throw of a campaign, in campaign (throw id) order.
struct CampaignReleases {
  Status status = Status::kOk;  ///< kOk; kPartial when read_campaign skipped throws (skip_bad)
  std::string message;          ///< "" or "N throw(s) skipped"
  std::string campaign;         ///< the folder (Campaign::dir)
  std::string aero_source;      ///< the table used: a path, or "<wind_tunnel.csv> (reduced)"
  std::vector<std::string> warnings;  ///< read_campaign's (skipped throws, small track gaps)
  std::vector<int> throw_id;          ///< one per estimate
  std::vector<ReleaseEstimate> estimates;
  /// One line per throw: "throw NN: " + ReleaseEstimate::brief_report().
  std::string brief_report() const;
};

/// @brief Estimate every throw's release with the campaign's reduced tunnel table (unless
/// options.aero_given) and field air (unless options.env).
/// @throws as estimate_release() and reduce_wind_tunnel(), naming the file
CampaignReleases estimate_campaign_releases(const Campaign& campaign,
                                            const CampaignReleaseOptions& options = {});

/// The JSON object `jav_sim release DIR --json` prints (Python's to_dict()): campaign, aero,
/// warnings, throws [release_estimate_json() + throw_id]. @param indent as nlohmann dump
std::string campaign_releases_json(const CampaignReleases& r, int indent = 2);

}  // namespace turbojav
