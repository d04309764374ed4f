#pragma once
/// @file fit_campaign.hpp
/// @brief `jav_sim fit`: the paper's section 3.1 on a campaign. Least-squares k of the quadratic
/// pitch damping (eq. 6) over all throws (objective in fit.hpp), simulation A (k = 0) against the
/// fitted simulation B, per-throw errors against the tape, and the data of Fig. 3.
#include <string>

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

struct FitCampaignResult {
  std::string json;      ///< {k, k_std, baseline, final, throws, ...}
  std::string table;     ///< readable before/after table and summary
  std::string fig3_csv;  ///< measured, simulation A and B of fig3_throw (empty if none)
};

FitCampaignResult fit_campaign(const std::string& dir, const FitCampaignOptions& options = {});

}  // namespace turbojav
