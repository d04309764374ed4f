#pragma once
/// @file fit_campaign.hpp
/// @brief `jav_sim fit`: the paper's section 3.1 on a campaign. Least-squares k of the quadratic
/// pitch damping (eq. 6) over all throws (objective in fit.hpp), simulation A (k = 0) against the
/// fitted simulation B, per-throw errors against the tape, and the data of Fig. 3.
///
/// The result is data (FitCampaignResult); the JSON (`jav_sim fit --json`), the readable table
/// and the Fig. 3 CSV are written from it by fit_campaign_json(), fit_campaign_table() and
/// fit_campaign_fig3_csv() (fit_campaign_write.cpp).
#include <string>
#include <vector>

#include "turbojav/fit.hpp"
#include "turbojav/residuals.hpp"
#include "turbojav/simulate.hpp"
#include "turbojav/status.hpp"

namespace turbojav {

struct FitCampaignOptions {
  std::string effect = "pitch_damping_quadratic";  ///< the term whose parameter is fitted
  int fig3_throw = 0;    ///< > 0: also return Fig. 3 data of this throw id
  double fig3_k = -1.0;  ///< k of simulation B in Fig. 3; < 0 = the fitted k
  double tape_sigma_m = 0.05;
  int threads = 0;
  bool verbose = false;
  std::string javelin_path;
};

/// Fig. 3 of one throw: the measured track, simulation A (the nominal model) and simulation B
/// (the fitted one, or k = FitCampaignOptions::fig3_k) from the throw's release estimate,
/// sampled at 100 Hz to the landing.
struct Fig3Data {
  int throw_id = 0;                    ///< 0: no Fig. 3 asked for
  double k_simulation_B = 0.0;         ///< the parameter of simulation B
  Track measured;                      ///< the field track
  std::vector<double> alpha_meas_rad;  ///< track_alpha_rad(measured)
  SimResult simulation_A, simulation_B;
};

/// The finding of fit_campaign as data.
struct FitCampaignResult {
  Status status = Status::kOk;      ///< the fit's status (converged / not_converged / ...)
  std::string message;              ///< the fit's message
  std::string effect;               ///< the fitted term
  std::string param_name;           ///< its parameter, e.g. "k" (the JSON keys k and k_std)
  std::string full_param_name;      ///< "<effect>.<param>", e.g. "pitch_damping_quadratic.k"
  double param = 0.0;               ///< fitted value
  double param_std = 0.0;           ///< Gauss-Newton sigma, scaled by the reduced chi^2
  TrackNoise noise;                 ///< sigma of the flight-track samples used in the objective
  double rms_normalised = 0.0;      ///< sqrt(chi2_tracks / n): 1 = camera noise
  Metrics baseline, final_metrics;  ///< simulation A, simulation B
  std::vector<ThrowErrors> baseline_throws, final_throws;  ///< per throw, campaign order
  Fig3Data fig3;
  /// Effect, parameter with its sigma, median |distance error| A -> B.
  std::string brief_report() const;
};

/// @brief Fit and compare. @throws DataError / InvalidInput / SolverError
FitCampaignResult fit_campaign(const std::string& dir, const FitCampaignOptions& options = {});

/// The result as one JSON object, indented by 2: what `jav_sim fit --json` prints.
std::string fit_campaign_json(const FitCampaignResult& r);
/// The readable before/after table and summary (what `jav_sim fit` prints).
std::string fit_campaign_table(const FitCampaignResult& r);
/// Fig. 3 as CSV series,t_s,x_m,y_m,phi_deg,alpha_deg (empty if r.fig3.throw_id == 0).
std::string fit_campaign_fig3_csv(const FitCampaignResult& r);

}  // namespace turbojav
